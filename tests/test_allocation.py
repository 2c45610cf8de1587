"""Thrust allocation: explicit = QP reference, sectors, tau reproduced, continuity,
region counts two ways, infeasible commands, bad layouts, CLI."""
import json
import math

import numpy as np
import pytest
from helpers import run_cli

from shiphandling.analysis.allocation.study import (
    command_series,
    count_regions_by_sampling,
    follow_rate_limited,
    run_method,
)
from shiphandling.shipdata.dp import allocator_with_cache, load_layout, load_regions, save_regions
from shiphandling.sim.dp.allocation import (
    AllocationError,
    ConventionalAllocator,
    ExplicitAllocator,
    QPAllocator,
    make_allocator,
)
from shiphandling.sim.dp.thrusters import LayoutError, Thruster, ThrusterLayout
from shiphandling.sim.units import DEG


def layouts():
    base = load_layout()
    out = [(f"table1-{d}", base.with_theta_max(d * DEG)) for d in (90, 60)]
    rng = np.random.default_rng(5)
    for k in range(4):
        n = 3 + k % 2
        ths = []
        for i in range(n):
            a = 2 * math.pi * i / n + rng.uniform(-0.3, 0.3)
            r = rng.uniform(0.5, 1.5)
            ths.append(Thruster(f"T{i}", r * math.cos(a), r * math.sin(a), a + math.pi,
                                rng.uniform(45, 90) * DEG))
        out.append((f"random-{k}", ThrusterLayout(tuple(ths), f"random {k}")))
    return out


LAYOUTS = layouts()


@pytest.mark.parametrize("name,layout", LAYOUTS, ids=[n for n, _ in LAYOUTS])
def test_explicit_equals_qp_and_meets_every_constraint(name, layout):
    ex, qp = ExplicitAllocator.build(layout), QPAllocator(layout)
    rng = np.random.default_rng(1)
    taus = np.vstack([rng.uniform(-1, 1, (1500, 3)), rng.uniform(-1, 1, (300, 3)) * 50])
    b = ex.allocate_batch(taus)
    ref = [qp.allocate(t) for t in taus]
    feas = np.array([r.feasible for r in ref])
    assert np.array_equal(b["feasible"], feas)
    T_ref = np.array([r.T_ex for r in ref])
    scale = np.maximum(np.linalg.norm(T_ref, axis=1), 1e-12)
    rel = np.linalg.norm(b["T_ex"] - T_ref, axis=1) / scale
    assert rel[feas].max() < 1e-9
    ok = b["feasible"]
    assert np.all(layout.sector_violation(b["T_ex"][ok]) <= 1e-9 * scale[ok])
    np.testing.assert_allclose(layout.forces(b["T_ex"][ok]), taus[ok], atol=1e-9 * 50)
    # scalar path equals batch path
    for i in range(0, 1800, 97):
        a = ex.allocate(taus[i])
        np.testing.assert_allclose(a.T_ex, b["T_ex"][i], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name,layout", LAYOUTS[:2], ids=["90", "60"])
def test_c_is_continuous_across_region_boundaries(name, layout):
    ex = ExplicitAllocator.build(layout)
    rng = np.random.default_rng(2)
    a = rng.uniform(-1, 1, (20000, 3))
    step = rng.normal(size=(20000, 3))
    h = 1e-3
    b = a + h * step / np.linalg.norm(step, axis=1, keepdims=True)
    ra, rb = ex.allocate_batch(a), ex.allocate_batch(b)
    crossing = ra["region"] != rb["region"]
    assert crossing.sum() >= 10                   # the test does cross boundaries
    jump = np.linalg.norm(ra["T_ex"] - rb["T_ex"], axis=1)
    lipschitz = max(np.linalg.norm(m, 2) for m in ex.M)
    assert jump[crossing].max() <= 1.001 * lipschitz * h   # no jump at any boundary


def test_region_counts_two_ways_and_redundant_rows():
    base = load_layout()
    counts = {}
    for deg in (90, 60):
        lay = base.with_theta_max(deg * DEG)
        ex = ExplicitAllocator.build(lay)
        sampled = count_regions_by_sampling(lay, 1500)
        assert sampled == set(ex.active)
        counts[deg] = ex.n_regions
        # no duplicate laws: distinct regions have distinct gain matrices
        flat = ex.M.reshape(ex.n_regions, -1)
        d = np.linalg.norm(flat[:, None] - flat[None], axis=2) + np.eye(ex.n_regions)
        assert d.min() > 1e-9
        # regions do not overlap: a random interior point lies in exactly one region
        taus = np.random.default_rng(0).uniform(-1, 1, (2000, 3))
        inside = np.stack([np.all(taus @ h.T <= -1e-9, axis=1) for h in ex.H], axis=1)
        assert inside.sum(axis=1).max() <= 1
        # theta < 90: the two side rows per thruster only (T_x >= 0 is implied)
        assert lay.G.shape[0] == (3 if deg == 90 else 6)
    assert counts == {90: 6, 60: 17}


def test_tau_zero_and_conventional():
    lay = load_layout().with_theta_max(60 * DEG)
    for alloc in (ExplicitAllocator.build(lay), QPAllocator(lay), ConventionalAllocator(lay)):
        r = alloc.allocate([0, 0, 0])
        assert r.feasible and np.all(r.T_ex == 0)
    conv = ConventionalAllocator(lay).allocate([0.3, -0.2, 0.1])
    np.testing.assert_allclose(lay.forces(conv.T_ex), [0.3, -0.2, 0.1], atol=1e-12)
    np.testing.assert_allclose(conv.T_ex, np.linalg.pinv(lay.A) @ [0.3, -0.2, 0.1], atol=1e-12)


def test_infeasible_commands_get_least_violation_flagged():
    lay = load_layout().with_theta_max(0.0)
    qp = QPAllocator(lay)
    ok = qp.allocate([-1.0, 0.0, 0.0])               # thruster 1 pushes astern: reachable
    assert ok.feasible
    bad = qp.allocate([0.0, 1.0, 0.3])
    assert not bad.feasible
    assert lay.sector_violation(bad.T_ex) <= 1e-9    # still inside the sectors
    # least violation: no sector-respecting allocation gets closer (random search)
    best = np.linalg.norm(lay.forces(bad.T_ex) - [0.0, 1.0, 0.3])
    rng = np.random.default_rng(0)
    for _ in range(2000):
        T = np.zeros(6)
        T[0::2] = rng.uniform(0, 2, 3)
        assert np.linalg.norm(lay.forces(T) - [0.0, 1.0, 0.3]) >= best - 1e-9
    with pytest.raises(LayoutError, match="theta_max > 0"):
        ExplicitAllocator.build(lay)


def test_bad_layouts_and_commands():
    with pytest.raises(LayoutError, match="rank-deficient"):
        ThrusterLayout((Thruster("a", 0, 0, 0.0), Thruster("b", 0, 0, 0.0)))
    with pytest.raises(LayoutError, match="at least 2"):
        ThrusterLayout((Thruster("a", 1, 0, 0.0),))
    with pytest.raises(LayoutError, match=r"\[0, 90\]"):
        load_layout().with_theta_max(100 * DEG)
    with pytest.raises(AllocationError, match="finite"):
        QPAllocator(load_layout()).allocate([0, np.nan, 0])
    with pytest.raises(AllocationError, match="allocator must be one of"):
        make_allocator("magic", load_layout())


def test_explicit_regions_survive_save_and_load(tmp_path):
    lay = load_layout().with_theta_max(60 * DEG)
    ex = ExplicitAllocator.build(lay)
    path = save_regions(ex, tmp_path / "r.npz")
    again = allocator_with_cache("explicit", lay, cache=path)
    t = np.random.default_rng(3).uniform(-1, 1, (100, 3))
    np.testing.assert_array_equal(again.allocate_batch(t)["T_ex"], ex.allocate_batch(t)["T_ex"])
    with pytest.raises(LayoutError, match="another layout"):
        load_regions(load_layout().with_theta_max(90 * DEG), path)


def test_comparison_energy_order_sectors_and_follower():
    base = load_layout()
    t, taus = command_series()
    conv = run_method("conv", ConventionalAllocator(base), t, taus)
    runs = {d: run_method(str(d), ExplicitAllocator.build(base.with_theta_max(d * DEG)), t, taus)
            for d in (90, 60)}
    # Table 2's order: narrower sectors cost energy; no constraint is cheapest
    assert conv.thrust_cost < runs[90].thrust_cost < runs[60].thrust_cost
    assert np.max(conv.max_abs_theta_deg(base)) > 170          # swings round freely
    for d, r in runs.items():
        assert np.max(r.max_abs_theta_deg(base)) <= d + 1e-6     # stays in its sector
    f = follow_rate_limited(base.with_theta_max(60 * DEG), runs[60], slew_rate_degps=1e6,
                            hold_fraction=0.0)
    assert f["rms_force_error"] < 1e-6                          # an unlimited slew follows exactly
    slow = follow_rate_limited(base.with_theta_max(60 * DEG), runs[60], slew_rate_degps=5)
    assert slow["rms_force_error"] > 1e-3 and slow["time_at_slew_limit_s"] > 0


def test_cli(tmp_path):
    p = run_cli("allocation", "solve", "--theta-max", "60", "--method", "explicit",
                "--tau", "1,0,0", "--tau", "0.2,-0.5,0.1", "--json")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert set(rows[0]) == {"tau", "thrust", "angle_deg", "T_ex", "feasible"}
    assert all(-180 <= a <= 180 for r in rows for a in r["angle_deg"])
    csv = tmp_path / "t.csv"
    csv.write_text("X,Y,N\n0.1,0.2,0.3\n-0.4,0,0.1\n")
    q = run_cli("allocation", "solve", "--theta-max", "90", "--method", "qp", "--tau-file", csv,
                "--json")
    assert q.returncode == 0 and len(json.loads(q.stdout)) == 2
    r = run_cli("allocation", "regions", "--theta-max", "60", "--plot", tmp_path / "r.png",
                "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["regions_enumerated"] == 17
    c = run_cli("allocation", "compare", "--plot", tmp_path / "figs", "--json")
    assert c.returncode == 0 and len(list((tmp_path / "figs").glob("*.png"))) == 3
    for args, needle in [(["--theta-max", "120", "--tau", "1,0,0"], "theta-max"),
                         (["--tau", "1,nan,0"], "finite"), (["--tau", "1,0"], "three values")]:
        b = run_cli("allocation", "solve", *args)
        assert b.returncode == 2 and needle in b.stderr and "Traceback" not in b.stderr


NARROW = ("table1-10", load_layout().with_theta_max(10 * DEG))


def _special_taus(ex, rng):
    """Axis directions, cube corners and edges (face ties), tau = 0, and points on region
    boundaries (the midpoint of a short step that changes region, bisected)."""
    axes = np.vstack([np.eye(3), -np.eye(3)])
    corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
    edges = np.array([[1, 1, 0], [0, -1, 1], [-1, 0, -1], [0.5, 0.5, 0.2]], float)
    a = rng.uniform(-1, 1, (4000, 3))
    b = a + 1e-3 * rng.normal(size=a.shape)
    ra, rb = ex.allocate_batch(a)["region"], ex.allocate_batch(b)["region"]
    lo, hi = a[ra != rb], b[ra != rb]
    for _ in range(40):                  # bisect onto the boundary
        mid = 0.5 * (lo + hi)
        same = ex.allocate_batch(mid)["region"] == ex.allocate_batch(lo)["region"]
        lo, hi = np.where(same[:, None], mid, lo), np.where(same[:, None], hi, mid)
    return np.vstack([axes, corners, edges, np.zeros((1, 3)), lo])


def _angle_diff_deg(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("name,layout", LAYOUTS + [NARROW], ids=[n for n, _ in LAYOUTS] + ["10"])
def test_the_float_path_equals_the_batch_and_the_qp(name, layout):
    """allocate_floats (plain floats, the region table) against allocate_batch and the
    online QP, on random commands, large ones, face ties and boundary points."""
    ex, qp = ExplicitAllocator.build(layout), QPAllocator(layout)
    rng = np.random.default_rng(11)
    taus = np.vstack([rng.uniform(-1, 1, (600, 3)), rng.uniform(-1, 1, (100, 3)) * 80,
                      rng.uniform(-1, 1, (100, 3)) * 1e-3, _special_taus(ex, rng)])
    b = ex.allocate_batch(taus)
    floats = [ex.allocate_floats(*t) for t in taus.tolist()]
    T = np.array([f.T_ex for f in floats])
    scale = np.maximum(1.0, np.abs(taus).max(axis=1))[:, None]
    assert np.array_equal([f.feasible for f in floats], b["feasible"])
    np.testing.assert_allclose(T / scale, b["T_ex"] / scale, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.array([f.thrust for f in floats]) / scale,
                               b["thrust"] / scale, rtol=0, atol=1e-12)
    moving = b["thrust"] > 1e-6 * scale
    assert _angle_diff_deg(np.array([f.angle_deg for f in floats]), b["angle_deg"])[moving].max() < 1e-6
    ref = [qp.allocate(t) for t in taus]
    assert np.array_equal([r.feasible for r in ref], b["feasible"])
    T_ref = np.array([r.T_ex for r in ref])
    np.testing.assert_allclose(T / scale, T_ref / scale, rtol=0, atol=1e-9)
    thr, ang = layout.thrust_and_angle(b["T_ex"])
    np.testing.assert_allclose(b["thrust"], thr, rtol=1e-12, atol=1e-15)
    assert _angle_diff_deg(b["angle_deg"], ang)[moving].max() < 1e-6
    assert np.all(np.abs(b["angle_deg"]) <= 180.0)
    if name == "10":
        assert not all(r.feasible for r in ref)          # the narrow layout tests the fallback


@pytest.mark.parametrize("deg", [90, 60, 30, 10])
def test_every_resolved_cell_of_the_region_table_lies_in_its_region(deg):
    """The table's claim: a cell that names a region holds only taus of that region."""
    ex = ExplicitAllocator.build(load_layout().with_theta_max(deg * DEG))
    table, g = ex.table.table, ex.table.grid
    assert ex.table.resolved_fraction > 0.85
    rng = np.random.default_rng(deg)
    f, i, j = (rng.integers(0, s, 20000) for s in (6, g, g))
    keep = table[f, i, j] >= 0
    f, i, j = f[keep], i[keep], j[keep]
    uv = np.stack([i, j], 1) + rng.uniform(0, 1, (f.size, 2))
    uv = uv * 2.0 / g - 1.0
    axis, sign = f // 2, np.where(f % 2, -1.0, 1.0)
    taus = np.zeros((f.size, 3))
    others = np.array([(1, 2), (0, 2), (0, 1)])[axis]
    taus[np.arange(f.size), axis] = sign
    taus[np.arange(f.size), others[:, 0]] = uv[:, 0]
    taus[np.arange(f.size), others[:, 1]] = uv[:, 1]
    taus *= rng.uniform(0.01, 50, (f.size, 1))
    worst = np.array([np.max(ex.H[r] @ t) for r, t in zip(table[f, i, j], taus)])
    assert worst.max() <= 1e-12 * np.abs(taus).max()
    assert np.array_equal(ex.table.lookup_batch(taus), table[f, i, j])


def test_the_float_path_refuses_bad_commands():
    ex = ExplicitAllocator.build(load_layout().with_theta_max(60 * DEG))
    for bad in [("a", 0, 0), (0, None, 0), (0, 0, float("nan")), (math.inf, 0, 0)]:
        with pytest.raises(AllocationError, match="tau must be"):
            ex.allocate_floats(*bad)
    r = ex.allocate_floats(0, 0, 0)
    assert r.feasible and r.T_ex == (0.0,) * 6 and r.region >= 0

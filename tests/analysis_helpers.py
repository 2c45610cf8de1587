"""Synthetic closed-loop trials with a known virtual helmsman, for analysis tests."""
import numpy as np

from shiphandling.experiments.lifecycle import virtual_operator
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.trial_log import read_trial
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.units import DEG
from shiphandling.specs.course import TrialSpec
from shiphandling.specs.operators import operator_from_table


def synthetic_trial(tmp, ship="A10-10", sea="heavy", seed=0, remnant_deg=0.0, duration=600.0,
                    run_in=60.0, disturbance="random", kind="mcruer"):
    """Run a trial with a McRuer helmsman; returns (log, operator, spec)."""
    spec = TrialSpec(study="synthetic", participant="P1", block="b", sequence=1,
                     trial=f"{ship}-{sea}-{disturbance}-{seed}-{remnant_deg}-{duration}",
                     ship=load_ship(ship), sea=load_sea(sea), duration_s=duration,
                     run_in_s=run_in, seed=seed, disturbance=disturbance,
                     operator=operator_from_table({"kind": kind, "remnant_rms_deg": remnant_deg}))
    r = run_trial(spec, tmp)
    return read_trial(r["path"]), virtual_operator(spec), spec


def analysed(log, run_in=60.0):
    f = log.frame[log.frame["t_s"] >= run_in - 1e-9]
    return (f["disturbance_radps"].to_numpy(), f["heading_error_deg"].to_numpy() * DEG,
            f["helm_cmd_rad"].to_numpy())


def errors(df, truth, band=(0.05, 0.5)):
    """Gain error (dB) and phase error (deg) against the true describing function."""
    m = (df.omega >= band[0]) & (df.omega <= band[1])
    G = truth(df.omega[m])
    return (20 * np.log10(np.abs(df.G[m]) / np.abs(G)), np.degrees(np.angle(df.G[m] / G)), m)

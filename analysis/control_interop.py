"""The project's models and measurements as python-control objects.

- :func:`analysis.ship_response.ship_tf`, ``gear_tf``, ``plant_tf``: (2.1), (2.2) and their
  series as named transfer functions (``delta_cmd`` -> ``delta`` -> ``psi``);
- :func:`nonlinear_ship`: the simulated ship + steering gear of sim.core - the nonlinear
  Nomoto model (AII.1) with the cubic spiral term, the rudder angle and rate limits of
  (AII.2) - as a ``control.NonlinearIOSystem`` (inputs ``delta_cmd``, ``disturbance``;
  states ``psi``, ``r``, ``z``, ``delta``; outputs ``psi``, ``r``, ``delta``);
- :func:`describing_function_frd` and :func:`measured_loop_frd`: a measured describing
  function G_H (2.6), and the loop G_H G_G G_S it closes, as
  ``control.FrequencyResponseData`` on the analysed band (so ``control.margin`` and
  ``bode_plot`` apply and agree with the project; ``all_bins=True`` for every bin).
"""

from __future__ import annotations

import control
import numpy as np

from shiphandling.sim.core import DEFAULT_DT, derivatives, model_params
from shiphandling.sim.frequency import plant_response
from shiphandling.sim.ship import ShipParams

from .helmsman.describing_function import DescribingFunction
from .ship_response import gear_tf, plant_tf, ship_tf

__all__ = ["ship_tf", "gear_tf", "plant_tf", "nonlinear_ship", "describing_function_frd",
           "measured_loop_frd"]


def nonlinear_ship(ship: ShipParams, dt_for_TE0: float = DEFAULT_DT) -> control.NonlinearIOSystem:
    """Ship + gear of sim.core as a continuous nonlinear I/O system. The commanded rudder
    is clipped to the rudder limit and the gear's rate to its limit, as in the core;
    with TE = 0 the gear is the core's one-step lag at ``dt_for_TE0``."""
    p = model_params(ship, dt_for_TE0)
    limit = ship.rudder_max

    def update(t, x, u, params):
        cmd = min(max(float(u[0]), -limit), limit)
        return np.array(derivatives(tuple(float(v) for v in x), cmd, float(u[1]), p))

    def output(t, x, u, params):
        return np.array([x[0], x[1], x[3]])

    return control.nlsys(update, output, inputs=["delta_cmd", "disturbance"],
                         states=["psi", "r", "z", "delta"], outputs=["psi", "r", "delta"],
                         name=f"nonlinear {ship.name}")


def _bins(df: DescribingFunction, all_bins: bool) -> np.ndarray:
    """The bins handed to python-control: the analysed band (``df.in_band()``, the bins
    every figure and loop measure of the project uses) unless ``all_bins``."""
    return np.ones(df.omega.shape, bool) if all_bins else df.in_band()


def describing_function_frd(df: DescribingFunction,
                            all_bins: bool = False) -> control.FrequencyResponseData:
    """The measured G_H (heading error ``e`` -> helm ``delta_cmd``) on the analysed band
    (``df.band``). ``all_bins=True`` gives every Welch bin up to Nyquist, where, outside
    the band, the estimate is noise (|G| of 1e7 was seen) and ``control.margin`` finds
    crossings of it at 11-53 rad/s."""
    m = _bins(df, all_bins)
    return control.frd(np.asarray(df.G, complex)[m], np.asarray(df.omega, float)[m],
                       inputs="e", outputs="delta_cmd", name="helmsman G_H")


def measured_loop_frd(df: DescribingFunction, ship: ShipParams,
                      all_bins: bool = False) -> control.FrequencyResponseData:
    """The loop G_H G_G G_S (``e`` -> ``psi``) on the analysed band, or every bin with
    ``all_bins`` (see :func:`describing_function_frd`). ``control.margin`` of it agrees
    with the project's crossover and phase margin within their intervals."""
    m = _bins(df, all_bins)
    w = np.asarray(df.omega, float)[m]
    return control.frd(np.asarray(df.G, complex)[m] * plant_response(ship, w), w, inputs="e",
                       outputs="psi", name="loop G_H G_G G_S")

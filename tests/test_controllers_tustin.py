"""The McRuer helmsman's Tustin discretisation (written with numpy) against
scipy.signal's tf2ss + cont2discrete(method="bilinear"), to the bit."""
import warnings

import numpy as np
import pytest
from scipy.signal import cont2discrete, tf2ss

from shiphandling.sim.controllers import McRuerHelmsman, tustin_lead_lag


def _scipy(Kp, TL, TI, TN, dt):
    num, den = Kp * np.array([TL, 1.0]), np.polymul([TI, 1.0], [TN, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")              # TL = 0: "badly conditioned"
        A, B, C, D = tf2ss(num, den)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), dt, method="bilinear")
    return ([list(r) for r in Ad], list(Bd[:, 0]), list(Cd[0]), float(Dd[0, 0]))


def _bits(x):
    return np.asarray(np.hstack([np.ravel(v) for v in x]), float).view(np.int64).tolist()


def test_tustin_equals_scipy_to_the_bit():
    rng = np.random.default_rng(12)
    for k in range(2000):
        args = (rng.uniform(0.1, 20), 0.0 if k % 7 == 0 else rng.uniform(0, 60),
                rng.uniform(0.05, 5), rng.uniform(0.05, 0.5), rng.choice([0.01, 0.05, 0.1]))
        assert _bits(tustin_lead_lag(*args)) == _bits(_scipy(*args)), args


@pytest.mark.parametrize("TL", [0.0, 12.5])
def test_the_helmsman_uses_it(TL):
    h = McRuerHelmsman(2.0, TL, TI=1.0, tau=0.3, TN=0.2, dt=0.05)
    assert _bits(h._ss) == _bits(_scipy(2.0, TL, 1.0, 0.2, 0.05))

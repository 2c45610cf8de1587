"""Brent's bounded scalar minimisation, step for step as scipy.optimize's
``minimize_scalar(method="bounded")`` (fminbound) takes it, on plain floats.

phase_compensation (sim.frequency) refines theta_c's frequency with it. Importing
scipy.optimize costs about 0.3 s of every command that tunes a helmsman or prints a
ship's theta_c, for one call of this short loop; so the loop is here, with the same
arithmetic (golden-section and parabolic steps, tolerances sqrt(2.2e-16)|x| + xatol/3),
and tests/test_bounded_search.py checks it gives scipy's x and f(x) to the bit.
Algorithm: R. P. Brent, Algorithms for Minimization without Derivatives (1973), ch. 5;
code structure after scipy (BSD-3-Clause).
"""

from __future__ import annotations

import math

__all__ = ["minimize_bounded"]

_SQRT_EPS = math.sqrt(2.2e-16)
_GOLDEN = 0.5 * (3.0 - math.sqrt(5.0))


def _sign_nonzero(x: float) -> int:
    """numpy's ``sign(x) + (x == 0)``: -1 or 1."""
    return -1 if x < 0 else 1


def minimize_bounded(func, lo: float, hi: float, xatol: float = 1e-5,
                     maxiter: int = 500) -> tuple[float, float]:
    """(x, func(x)) minimising ``func`` on [lo, hi] (finite, lo <= hi)."""
    lo, hi = float(lo), float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise ValueError(f"bounds must be finite with lo <= hi, got ({lo!r}, {hi!r})")
    a, b = lo, hi
    fulc = a + _GOLDEN * (b - a)
    nfc = xf = x = fulc
    rat = e = 0.0
    fx = func(x)
    num = 1
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    while abs(xf - xm) > (tol2 - 0.5 * (b - a)):
        golden = True
        if abs(e) > tol1:                       # try a parabolic fit
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (a - xf) and p < q * (b - xf):
                rat = (p + 0.0) / q
                x = xf + rat
                if (x - a) < tol2 or (b - x) < tol2:
                    rat = tol1 * _sign_nonzero(xm - xf)
            else:
                golden = True
        if golden:                              # a golden-section step
            e = (a - xf) if xf >= xm else (b - xf)
            rat = _GOLDEN * e
        x = xf + _sign_nonzero(rat) * max(abs(rat), tol1)
        fu = func(x)
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = _SQRT_EPS * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
        if num >= maxiter:
            break
    return xf, fx

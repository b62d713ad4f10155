"""Brent's method for a root in a bracket: scipy.optimize.brentq's algorithm, step for step.

The linear critical speed refines its bracket with it. scipy's implementation (its ``brentq.c``)
is followed operation for operation, so the root is the same float; importing scipy.optimize
only for it costs a process most of a second.
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: scipy.optimize.brentq's default relative tolerance, 4 machine epsilons.
RTOL = 4 * 2.220446049250313e-16


def brentq(f: Callable[[float], float], a: float, b: float, xtol: float = 2e-12, rtol: float = RTOL,
           maxiter: int = 100) -> float:
    """A root of ``f`` in [a, b], where f(a) and f(b) differ in sign, to ``xtol + rtol·|x|``.

    Raises ValueError if the signs do not differ or f returns NaN, RuntimeError if ``maxiter``
    iterations do not converge (as scipy.optimize.brentq does).
    """
    if xtol <= 0:
        raise ValueError(f"xtol = {xtol!r}: expected > 0")
    if rtol < RTOL:
        raise ValueError(f"rtol = {rtol!r}: expected at least {RTOL!r}")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = _value(f, xpre), _value(f, xcur)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # a good short step
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = _value(f, xcur)
    raise RuntimeError(f"brentq: no convergence after {maxiter} iterations (last x = {xcur!r})")


def _value(f: Callable[[float], float], x: float) -> float:
    y = float(f(x))
    if math.isnan(y):
        raise ValueError(f"the function is NaN at x = {x!r}")
    return y

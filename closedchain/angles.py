"""Angles moved by whole turns: the one wrapping formula of closedchain.

A revolute joint at θ and at θ + 2πk is the same physical configuration (closedchain
compares angles modulo 2π), so every angle that leaves the tool is written once, in a
canonical turn: a revolute joint's angle in its limit range ``[lower, upper]`` when some
θ + 2πk lies there (the one nearest (−π, π]), else in (−π, π]; a continuous joint's (and
an unlimited revolute joint's) in (−π, π].
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np

TWO_PI = 2 * math.pi
#: Slack [rad] at the limits: a value within it of a limit counts as at the limit.
LIMIT_SLACK = 1e-10


@overload
def wrap_angle(x: float, lower: float = ..., upper: float = ...) -> float: ...
@overload
def wrap_angle(x: np.ndarray, lower: float | np.ndarray = ...,
               upper: float | np.ndarray = ...) -> np.ndarray: ...


def wrap_angle(x, lower=-math.inf, upper=math.inf):
    """``x`` [rad] moved by whole turns into ``[lower, upper]`` if a turn of it lies there
    (the turn nearest (−π, π]), else into (−π, π]; elementwise on arrays (with limits per
    element or shared).

    Unlimited (infinite) bounds give (−π, π]. A value that cannot be brought within the
    limits stays in (−π, π], so that an out-of-limits angle is reported as the smallest
    turn of it.
    """
    scalar = np.ndim(x) == 0
    if scalar and np.ndim(lower) == 0 and np.ndim(upper) == 0:
        return _wrap_one(float(x), float(lower), float(upper))
    x = np.asarray(x, dtype=float)
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    y = x - TWO_PI * np.ceil((x - math.pi) / TWO_PI)  # (−π, π]
    y = np.where(y > math.pi, y - TWO_PI, np.where(y <= -math.pi, y + TWO_PI, y))  # round-off
    finite = np.isfinite(lo) & np.isfinite(hi)
    with np.errstate(invalid="ignore"):
        up = y + TWO_PI * np.ceil((lo - LIMIT_SLACK - y) / TWO_PI)  # lowest turn >= lower
        down = y - TWO_PI * np.ceil((y - hi - LIMIT_SLACK) / TWO_PI)  # highest turn <= upper
        out = np.where(finite & (y < lo - LIMIT_SLACK) & (up <= hi + LIMIT_SLACK), up, y)
        out = np.where(finite & (y > hi + LIMIT_SLACK) & (down >= lo - LIMIT_SLACK), down,
                       out)
    return float(out) if scalar else out


def _wrap_one(x: float, lo: float, hi: float) -> float:
    """:func:`wrap_angle` of one value (the same steps in ``math``: a hundred times faster
    than numpy on a scalar; the tests compare the two)."""
    y = x - TWO_PI * math.ceil((x - math.pi) / TWO_PI)
    if y > math.pi:
        y -= TWO_PI
    elif y <= -math.pi:
        y += TWO_PI
    if math.isfinite(lo) and math.isfinite(hi):
        if y < lo - LIMIT_SLACK:
            up = y + TWO_PI * math.ceil((lo - LIMIT_SLACK - y) / TWO_PI)
            if up <= hi + LIMIT_SLACK:
                return up
        elif y > hi + LIMIT_SLACK:
            down = y - TWO_PI * math.ceil((y - hi - LIMIT_SLACK) / TWO_PI)
            if down >= lo - LIMIT_SLACK:
                return down
    return y


def wrap_difference(d: np.ndarray) -> np.ndarray:
    """Differences of angles [rad] moved by whole turns into [−π, π) (to round-off: a
    difference within an ulp of ±π may come out as either): the signed shortest turn from
    one angle to another (the one formula every comparison of angles uses).

    A floor, not numpy's ``%``: numpy's float modulo is not vectorised, and the cover's
    pair distances wrap hundreds of thousands of differences a scan."""
    return d - TWO_PI * np.floor((d + math.pi) * (1 / TWO_PI))

#!/usr/bin/env python3
"""Writes the Chebyshev table of util/erfcx.h: erfcx(x) = exp(x^2) erfc(x) for x in [0, 50]
as a function of y = 4 / (4 + x) in (0, 1] (smooth there, where it is not in x), on 64 equal
intervals of y, degree 7 in the local variable t in [-1, 1] of each, fitted at 40 digits by
mpmath. Run: python3 lib/util/erfcx_table.py > table.txt, then paste into erfcx.h. Prints the
worst relative error of the fits (before rounding to double) on stderr."""
import sys

import mpmath as mp

mp.mp.dps = 40
INTERVALS, DEGREE = 64, 7


def erfcx_of_y(y):
    x = 4 / y - 4
    return mp.exp(x * x) * mp.erfc(x)


worst = mp.mpf(0)
print("    // {c0, c1, ..., c7} of interval k: erfcx = sum c_i t^i, y = (k + (t + 1) / 2) / 64")
for k in range(INTERVALS):
    mid = (mp.mpf(k) + mp.mpf(1) / 2) / INTERVALS
    half = mp.mpf(1) / (2 * INTERVALS)
    g = lambda t: erfcx_of_y(mid + half * t) if mid + half * t > 0 else mp.mpf(0)
    poly = mp.chebyfit(g, [-1, 1], DEGREE + 1)  # highest power first
    for i in range(81):
        t = mp.mpf(-1) + mp.mpf(i) / 40
        if mid + half * t > 0:
            v = erfcx_of_y(mid + half * t)
            worst = max(worst, abs(mp.polyval(poly, t) - v) / v)
    coeffs = [float(c) for c in reversed(poly)]
    print("    {" + ", ".join(c.hex() for c in coeffs) + "},")
print("worst relative error of the fits:", mp.nstr(worst, 4), file=sys.stderr)

"""A star track as a servo reference: astropy samples at a coarse step,
interpolated so that position, velocity and acceleration are continuous.

The axis angle is sampled every ``step`` seconds (plus four samples beyond each
end); velocity and acceleration at each sample come from 9-point central
differences (error ~ step^8); between two samples a quintic Hermite polynomial
matches position, velocity and acceleration at both ends. The jerk (k''', which
the third-order HOSM reads) is piecewise quadratic. Positions are relative to
the axis angle at t = 0: the mount starts on target (``origin`` keeps the
absolute angle). Interpolation error: see test_sky.py (<= 1 mas at 1 s steps).
"""
import math

import numpy as np

#: 9-point central difference weights, first and second derivative
D1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
D2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])
HALF = 4                    # samples each side of a stencil


def sample_times(duration, step):
    """Sample instants [s]: HALF steps before 0 to HALF steps beyond the end of the
    last interval (which reaches past ``duration`` by at least one step)."""
    n = int(math.ceil(duration / step)) + 1
    return (np.arange(-HALF, n + HALF + 1) * step), n


class StarTrack:
    """Quintic Hermite interpolant of one axis angle; :meth:`derivatives` gives
    (k, k', k'', k''') [rad, rad/s, rad/s^2, rad/s^3] at time t [s]."""

    def __init__(self, samples, step):
        p = np.asarray(samples, dtype=float)
        self.step = float(step)
        self.origin = float(p[HALF])
        p = p - self.origin
        v = np.convolve(p, D1[::-1], mode='valid') / step
        a = np.convolve(p, D2[::-1], mode='valid') / step ** 2
        self.knots = (p[HALF:-HALF], v, a)
        self.coef = _quintic(p[HALF:-HALF], v * step, a * step ** 2)
        self.intervals = len(self.coef)

    def derivatives(self, t):
        h = self.step
        i = min(max(int(t // h), 0), self.intervals - 1)
        s = t / h - i
        c0, c1, c2, c3, c4, c5 = self.coef[i]
        k = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        k1 = c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
        k2 = 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
        k3 = 6 * c3 + s * (24 * c4 + s * 60 * c5)
        return (float(k), float(k1 / h), float(k2 / h ** 2), float(k3 / h ** 3))


def _quintic(p, V, A):
    """Rows (c0..c5) of s in [0, 1] per interval from positions p, scaled
    velocities V = v*step and accelerations A = a*step^2 at the knots."""
    dp = p[1:] - p[:-1]
    V0, V1, A0, A1 = V[:-1], V[1:], A[:-1], A[1:]
    c3 = 10 * dp - 6 * V0 - 4 * V1 - (3 * A0 - A1) / 2
    c4 = -15 * dp + 8 * V0 + 7 * V1 + (3 * A0 - 2 * A1) / 2
    c5 = 6 * dp - 3 * (V0 + V1) - (A0 - A1) / 2
    return [tuple(map(float, row)) for row in zip(p[:-1], V0, A0 / 2, c3, c4, c5)]

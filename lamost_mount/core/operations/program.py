"""Plans and the program reference: what the controllers follow when the drive is operated.

A :class:`Track` is one joint's track with JointTrajectory semantics: points at
times from an origin, each with a position and optionally a velocity and an
acceleration. Between two points the interpolant is the quintic Hermite polynomial
where both give position, velocity and acceleration, the cubic one where both give
position and velocity, the straight line otherwise; before the first point and
after the last the track is extrapolated from that point with its velocity and
acceleration (a missing one is 0): one point is a track triplet p + v t + a t^2 / 2.

An accepted slew becomes a :class:`Plan` (planning.py) and an accepted enable a hold
plan (one point, zero velocity and acceleration, at the axis' encoder position of the
sample it takes effect at). A plan holds exactly what a trajectory_msgs/JointTrajectory
carries - the sample it takes effect at (``k_eff``; on the wire header.stamp =
t(k_eff) = ``start_ns``), the joints, the points' times from the start [integer ns],
positions [rad], velocities [rad/s] and accelerations [rad/s^2] (float64, every point
has all three) - so a controller node that receives it as a message builds the same
:class:`Program` from the same numbers and computes the same reference, bit for bit.

:class:`Program` is one joint's ReferenceSource (core/contracts.py): at time t the
newest plan due (``k_eff`` <= the sample of t; of two plans due at one sample the later
one), evaluated as a Track from the plan's start. Before any plan it holds
``position``. A plan of one point is a hold: a fresh start for the controller (its
law is reset at the first sample of the plan, bumpless from the axis' position; the
control path asks :meth:`Program.restart`).

Units: SI; times in integer nanoseconds on the record, seconds (ns / 1e9) in the
arithmetic.
"""
from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..contracts import Derivatives

#: an interval's interpolant: linear, cubic or quintic Hermite
LINEAR, CUBIC, QUINTIC = 1, 3, 5


@dataclass(frozen=True)
class Plan:
    """A plan of the drive (module doc). ``arrive_ns``: the end of the slew's profile
    from the start (0 for a hold): where settle time is measured from, and where a
    client's stream takes over (core/track/on_plan.py); ``client``: who commanded it
    ('' for a hold)."""

    k_eff: int
    start_ns: int
    joints: tuple[str, ...]
    times_ns: tuple[int, ...]
    positions: tuple[tuple[float, ...], ...]        #: [point][joint]
    velocities: tuple[tuple[float, ...], ...]
    accelerations: tuple[tuple[float, ...], ...]
    arrive_ns: int = 0
    client: str = ''

    @property
    def hold(self) -> bool:
        """One point: a hold (a fresh start for the controller)."""
        return len(self.times_ns) == 1

    def track(self, joint: str) -> Track:
        """The Track of ``joint`` from the plan's start (s of graph time)."""
        j = self.joints.index(joint)
        return Track(self.start_ns / 1e9, [n / 1e9 for n in self.times_ns],
                     [p[j] for p in self.positions], [v[j] for v in self.velocities],
                     [a[j] for a in self.accelerations])


def hold_plan(k_eff: int, start_ns: int, joints: Sequence[str],
              positions: Sequence[float]) -> Plan:
    """A hold: one point at ``positions`` [rad], at rest."""
    zeros = tuple(0.0 for _ in joints)
    return Plan(int(k_eff), int(start_ns), tuple(joints), (0,),
                (tuple(float(p) for p in positions),), (zeros,), (zeros,))


def _coefficients(order: int, h: float, p: Sequence[float], v: Sequence[float],
                  a: Sequence[float]) -> tuple[float, ...]:
    """Coefficients c0..c5 in s = (t - t_i) / h of the interval's interpolant, from
    (p, v, a) at both ends (v, a scaled by h, h^2 inside)."""
    dp = p[1] - p[0]
    if order == LINEAR:
        return (p[0], dp, 0.0, 0.0, 0.0, 0.0)
    V0, V1 = v[0] * h, v[1] * h
    if order == CUBIC:
        return (p[0], V0, 3.0 * dp - 2.0 * V0 - V1, -2.0 * dp + V0 + V1, 0.0, 0.0)
    A0, A1 = a[0] * h * h, a[1] * h * h
    return (p[0], V0, A0 / 2.0, 10.0 * dp - 6.0 * V0 - 4.0 * V1 - (3.0 * A0 - A1) / 2.0,
            -15.0 * dp + 8.0 * V0 + 7.0 * V1 + (3.0 * A0 - 2.0 * A1) / 2.0,
            6.0 * dp - 3.0 * (V0 + V1) - (A0 - A1) / 2.0)


class Track:
    """One joint's track (module doc): origin ``t0`` [s], point times [s from t0],
    positions [rad]; velocities [rad/s] and accelerations [rad/s^2] per point, None for
    a point that does not give it (or None for all)."""

    def __init__(self, t0: float, times: Sequence[float], positions: Sequence[float],
                 velocities: Sequence[float | None] | None = None,
                 accelerations: Sequence[float | None] | None = None) -> None:
        n = len(times)
        if n < 1 or len(positions) != n:
            raise ValueError(f'track: one position per time, got {len(positions)} for {n}')
        vs = list(velocities) if velocities is not None else [None] * n
        acs = list(accelerations) if accelerations is not None else [None] * n
        self.t0 = float(t0)
        self.times = [float(x) for x in times]
        self.p = [float(x) for x in positions]
        self.v = vs
        self.a = acs
        self.coef = [self._interval(i) for i in range(n - 1)]
        self._i = 0

    def _interval(self, i: int) -> tuple[int, float, tuple[float, ...]]:
        """(order, h, coefficients) of the interval from point i to i + 1."""
        v0, v1, a0, a1 = self.v[i], self.v[i + 1], self.a[i], self.a[i + 1]
        order = LINEAR
        if v0 is not None and v1 is not None:
            order = QUINTIC if a0 is not None and a1 is not None else CUBIC
        h = self.times[i + 1] - self.times[i]
        pv = (v0 or 0.0, v1 or 0.0)
        pa = (a0 or 0.0, a1 or 0.0)
        return order, h, _coefficients(order, h, self.p[i:i + 2], pv, pa)

    @property
    def t_end(self) -> float:
        """The last point's time [s of graph time]."""
        return self.t0 + self.times[-1]

    def _from_point(self, i: int, dt: float) -> Derivatives:
        v, a = self.v[i] or 0.0, self.a[i] or 0.0
        return (self.p[i] + dt * (v + dt * a / 2.0), v + dt * a, a, 0.0)

    def derivatives(self, t: float) -> Derivatives:
        """(k, k', k'', k''') at t [s of graph time]."""
        tau = t - self.t0
        times = self.times
        if tau >= times[-1]:
            return self._from_point(len(times) - 1, tau - times[-1])
        if tau <= times[0]:
            return self._from_point(0, tau - times[0])
        i = self._i
        if not times[i] <= tau < times[i + 1]:
            i = self._i = bisect.bisect_right(times, tau) - 1
        order, h, (c0, c1, c2, c3, c4, c5) = self.coef[i]
        s = (tau - times[i]) / h
        if order == LINEAR:
            return (c0 + s * c1, c1 / h, 0.0, 0.0)
        k = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        k1 = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)))
        k2 = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))
        k3 = 6.0 * c3 + s * (24.0 * c4 + s * 60.0 * c5)
        return (k, k1 / h, k2 / (h * h), k3 / (h * h * h))


class Program:
    """One joint's program reference (module doc): a ReferenceSource over the plans.

    ``rate_hz``: the loop's rate (the sample of a time t is round(t * rate_hz));
    ``position`` [rad]: what it holds before any plan."""

    #: plans kept behind the newest one due (a late evaluation of an older sample)
    KEEP = 3

    def __init__(self, joint: str, rate_hz: float, position: float = 0.0) -> None:
        if not (math.isfinite(position) and rate_hz > 0):
            raise ValueError(f'program: position must be finite and rate_hz > 0, got '
                             f'{position!r}, {rate_hz!r}')
        self.joint, self.rate = joint, float(rate_hz)
        self.position = float(position)
        self.plans: list[tuple[Plan, Track]] = []
        self._restarted: Plan | None = None       # the newest hold a restart was told of

    def add(self, plan: Plan) -> None:
        """A plan of the drive (in order of k_eff); one without this joint is ignored."""
        if self.joint not in plan.joints:
            return
        if self.plans and plan.k_eff < self.plans[-1][0].k_eff:
            raise ValueError(f'program {self.joint}: plan for sample {plan.k_eff} after one '
                             f'for sample {self.plans[-1][0].k_eff}')
        self.plans.append((plan, plan.track(self.joint)))

    def current(self, t: float) -> tuple[Plan, Track] | None:
        """(plan, track) due at t [s], or None before the first."""
        k = int(round(t * self.rate))
        plans = self.plans
        for i in range(len(plans) - 1, -1, -1):
            if plans[i][0].k_eff <= k:
                if i > self.KEEP:
                    del plans[:i - self.KEEP]
                return plans[min(i, self.KEEP)]
        return None

    def derivatives(self, t: float) -> Derivatives:
        """(k, k', k'', k''') at t [s]."""
        now = self.current(t)
        if now is None:
            return (self.position, 0.0, 0.0, 0.0)
        return now[1].derivatives(t)

    def restart(self, t: float) -> bool:
        """True once for each hold plan, at the first t of it asked: the controller
        starts afresh there."""
        now = self.current(t)
        if now is None or not now[0].hold or now[0] is self._restarted:
            return False
        self._restarted = now[0]
        return True

    def extrapolating(self, t: float) -> bool:
        """t lies beyond the last point of a plan of several points."""
        now = self.current(t)
        return now is not None and not now[0].hold and t > now[1].t_end

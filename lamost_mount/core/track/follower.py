"""One axis following the trajectories a telescope control system sends.

:class:`TrackFollower` is a ReferenceSource (core/contracts.py): the controller's
reference k(t) and its derivatives, from the points it was given. The rules, each a
parameter (core/track/params.py; docs/trajectory.md):

- **Replacement: the splice** (ROS 1's joint trajectory controller, which suits a
  stream): a new trajectory takes over at the splice time - the newest sample, or the
  latest time the reference was already read at if later - from the reference's state
  there (position, velocity, acceleration) to its first point, and replaces everything
  after. What the reference gave before the splice never changes. A 20 Hz stream of
  single (time, position, velocity) triplets and a 10,000-point table are the same input.
- **Late points** (Rubin's TMA): a point due less than ``min_advance_s`` after the
  newest sample, or not after the splice, is ignored and counted; points with less
  than ``send_ahead_s`` of notice are counted (the recommended notice). A trajectory
  wholly in the past is refused.
- **Refused with the reason**: a non-finite value, a point outside the soft limits, a
  velocity or acceleration (given, or of the interpolation) beyond the axis' limits, a
  last point whose stop would leave the limits. A jump of the position at the first
  point against where the current reference would be above ``jump_tolerance``: with
  ``jump_policy`` 'refuse' refused, with 'blend' joined over at least ``blend_s`` (the
  new points before splice + blend_s are dropped; a trajectory ending sooner is joined
  to its last point) - refused if the join leaves the limits.
- **The stream runs out**: after the last point the reference goes on at the last
  velocity for at most ``extrapolation_s`` (less if the stop would then pass a limit),
  then stops under control (the drive's acceleration and jerk limits) and holds; the
  state says so, and a new trajectory takes over from there.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from ..contracts import Derivatives, ReferenceSource
from ..control.slew import JerkProfile, brake
from .segments import coefficients, evaluate, peaks_many


@dataclass(frozen=True)
class TrackRules:
    """An axis' rules for its trajectories (SI: s, rad, rad/s, rad/s^2, rad/s^3)."""

    lo: float                        #: soft limits
    hi: float
    v_max: float
    a_max: float
    j_max: float
    min_advance_s: float = 0.005
    send_ahead_s: float = 0.3
    extrapolation_s: float = 1.0
    jump_tolerance: float = 2.4e-5   #: 5 arcsec
    jump_policy: str = 'blend'
    blend_s: float = 0.5


@dataclass
class Track:
    """Points of one axis: absolute times [s] (strictly increasing), positions, and
    velocities / accelerations (NaN where not given)."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def cut(self, sel: slice | np.ndarray) -> 'Track':
        return Track(self.t[sel], self.p[sel], self.v[sel], self.a[sel])


@dataclass
class Verdict:
    """What became of a trajectory: accepted, or the reason it was refused."""

    accepted: bool
    reason: str = ''
    ignored_late: int = 0
    key: str = ''            #: the refusal's counter (Counters.refused)


def _refusal(key: str, why: str) -> Verdict:
    """A refusal, not counted (prepare's, in the worker thread)."""
    return Verdict(False, why, key=key)


@dataclass
class Prepared:
    """A trajectory whose points and segments passed the checks (TrackFollower.prepare)."""

    track: Track
    coefs: list[tuple[float, ...]]


@dataclass
class Counters:
    """What the follower took. Counted on the servo's side only (commit, and offer for
    its prepare's refusals): prepare runs in the input's worker thread."""
    accepted: int = 0
    refused: dict[str, int] = field(default_factory=dict)
    ignored_late: int = 0
    short_notice: int = 0


class TrackFollower:
    """The reference of one axis from its trajectories (module doc); before the first
    one it holds ``hold`` [rad], or follows ``base`` (a reference source the first
    trajectory joins from: an operated drive's plan, core/track/on_plan.py)."""

    def __init__(self, rules: TrackRules, hold: float,
                 base: ReferenceSource | None = None) -> None:
        self.rules = rules
        self.hold = float(hold)
        self.base = base
        self.starts: list[float] = []             # segment i from starts[i] ...
        self.coefs: list[tuple[float, ...]] = []  # ... its polynomial in t - starts[i]
        self.end_t = -math.inf                    # the last point [s]; after it the tail
        self.tail: JerkProfile | None = None      # coast at the last velocity, the stop
        self.coast_end = -math.inf
        self.read_to = -math.inf                  # the latest time read by derivatives
        self.counters = Counters()

    def clear(self) -> None:
        """Forget every trajectory: back to the hold (or the base) from now on."""
        self.starts, self.coefs = [], []
        self.end_t, self.tail, self.coast_end = -math.inf, None, -math.inf

    # ------------------------------------------------------------------ input
    def offer(self, now: float, new: Track, start: float | None = None) -> Verdict:
        """A trajectory received when ``now`` [s] is the newest sample's time;
        ``start`` [s]: where it takes over (its header's stamp; default its first point).
        The same as :meth:`commit` of :meth:`prepare`."""
        prepared = self.prepare(new, now)
        if isinstance(prepared, Verdict):
            return self.refuse(prepared.key, prepared.reason)
        return self.commit(now, prepared, start)

    def prepare(self, new: Track, now: float) -> 'Prepared | Verdict':
        """The checks of the points and the segments between them, which do not depend
        on the current reference (the work a long table costs: off the servo's
        thread); ``now``: the newest sample's time when it came."""
        if len(new) == 0:
            return _refusal('empty', 'empty trajectory')
        if not np.all(np.diff(new.t) > 0.0):
            return _refusal('order', 'point times not strictly increasing')
        if not new.t[-1] >= now:
            return _refusal('past', 'trajectory wholly in the past')
        why = self._check_points(new)
        if why:
            return _refusal(*why)
        coefs = [coefficients(new.t[i + 1] - new.t[i], new.p[i], new.p[i + 1], new.v[i],
                              new.v[i + 1], new.a[i], new.a[i + 1]) for i in range(len(new) - 1)]
        why = self._check_segments(new.t[:-1].tolist(), coefs, new)
        if why:
            return _refusal(*why)
        return Prepared(new, coefs)

    def commit(self, now: float, prep: 'Prepared', start: float | None = None) -> Verdict:
        """Splice a prepared trajectory in at ``now`` (a sample boundary): the late
        points dropped, the jump rule, the segment from the reference's state."""
        r, new = self.rules, prep.track
        t_s = self.splice_time(now, float(new.t[0]) if start is None else start)
        keep = (new.t >= now + r.min_advance_s) & (new.t > t_s)
        late = int(np.count_nonzero(~keep))
        if not keep.any():
            self.counters.ignored_late += late
            return self.refuse('late', 'every point later than the minimum advance')
        first = int(np.argmax(keep))
        jump = float(new.p[first] - self._ref(new.t[first])[0])
        if abs(jump) > r.jump_tolerance:
            if r.jump_policy == 'refuse':
                return self.refuse('jump', f'position jump {jump:.3g} rad at the first '
                                    f'point beyond {r.jump_tolerance:.3g} rad')
            after = keep & (new.t >= t_s + r.blend_s)
            first = int(np.argmax(after)) if after.any() else len(new) - 1
        join = self._join(t_s, new.cut(slice(first, first + 1)))
        why = self._check_segments([t_s], [join], new.cut(slice(first, first + 1)))
        if why:
            return self.refuse(*why)
        self._accept(t_s, [t_s] + new.t[first:-1].tolist(), [join] + prep.coefs[first:],
                     new)
        self.counters.ignored_late += late
        self.counters.short_notice += int(np.count_nonzero(new.t[first:] <
                                                           now + r.send_ahead_s))
        return Verdict(True, ignored_late=late)

    def splice_time(self, now: float, start: float) -> float:
        """Where a trajectory starting at ``start`` takes over: there, or at the
        current one's last point if it starts after it (a stream's next point joins
        the last one), never before the newest sample or a time already read."""
        return max(min(start, self.end_t), now, self.read_to)

    def refuse(self, key: str, why: str) -> Verdict:
        """A refusal: counted under ``key``, with the reason."""
        self.counters.refused[key] = self.counters.refused.get(key, 0) + 1
        return _refusal(key, why)

    def _check_points(self, new: Track) -> tuple[str, str] | None:
        r = self.rules
        if not (np.all(np.isfinite(new.t)) and np.all(np.isfinite(new.p))) or \
                np.any(np.isinf(new.v)) or np.any(np.isinf(new.a)):
            return 'non_finite', 'non-finite value'
        if np.any(new.p < r.lo) or np.any(new.p > r.hi):
            return 'limits', f'a position outside the soft limits [{r.lo:.6g}, {r.hi:.6g}] rad'
        if np.any(np.abs(new.v) > r.v_max):
            return 'velocity', f'a velocity beyond the axis limit {r.v_max:.6g} rad/s'
        if np.any(np.abs(new.a) > r.a_max):
            return 'acceleration', f'an acceleration beyond the axis limit {r.a_max:.6g} rad/s^2'
        v_end = float(new.v[-1]) if math.isfinite(new.v[-1]) else 0.0
        stop = JerkProfile(0.0, (new.p[-1], v_end, 0.0), brake(v_end, 0.0, r.a_max, r.j_max))
        if not r.lo <= stop.end[0] <= r.hi:
            return 'limits', 'the stop after the last point would leave the soft limits'
        return None

    def _join(self, t_s: float, first: Track) -> tuple[float, ...]:
        """The segment from the reference's state at t_s to the first point (by the
        fields that point has)."""
        p, v, a, _ = self._ref(t_s)
        return coefficients(first.t[0] - t_s, p, first.p[0], v, first.v[0],
                            a if math.isfinite(first.a[0]) else math.nan, first.a[0])

    def _check_segments(self, starts: list[float], coefs: list[tuple[float, ...]],
                        new: Track) -> tuple[str, str] | None:
        """The segments' positions within the soft limits, their velocities and (where
        the ends give velocities) accelerations within the axis' (all segments at once)."""
        if not coefs:
            return None
        r = self.rules
        t0 = np.asarray(starts, dtype=float)
        c = np.asarray(coefs, dtype=float)
        lo, hi, v, a = peaks_many(c, np.append(t0[1:], new.t[-1]) - t0)
        if np.any(lo < r.lo) or np.any(hi > r.hi):
            return 'limits', 'the interpolation between the points leaves the soft limits'
        if np.any(v > r.v_max * (1 + 1e-9)):
            return 'velocity', (f'the interpolated velocity {float(np.max(v)):.6g} rad/s '
                                'beyond the limit')
        curved = np.any(c[:, 2:] != 0.0, axis=1)
        if np.any(curved & (a > r.a_max * (1 + 1e-9))):
            return 'acceleration', (f'the interpolated acceleration {float(np.max(a[curved])):.6g}'
                                    ' rad/s^2 beyond the limit')
        return None

    def _accept(self, t_s: float, starts: list[float], coefs: list[tuple[float, ...]],
                new: Track) -> None:
        n = bisect.bisect_left(self.starts, t_s)
        self.starts = self.starts[:n] + starts
        self.coefs = self.coefs[:n] + coefs
        self.end_t = float(new.t[-1])
        end = evaluate(coefs[-1], self.end_t - starts[-1])
        self.tail = self._plan_tail(end[0], end[1])
        self.counters.accepted += 1

    def _plan_tail(self, p: float, v: float) -> JerkProfile:
        """Past the last point: the last velocity for at most extrapolation_s (less if
        the stop would pass a limit), then the stop, then at rest."""
        r = self.rules
        d_stop = JerkProfile(0.0, (0.0, v, 0.0), brake(v, 0.0, r.a_max, r.j_max)).end[0]
        room = (r.hi - p - d_stop) if v > 0 else (p + d_stop - r.lo) if v < 0 else math.inf
        coast = max(0.0, min(r.extrapolation_s, room / abs(v) if v else math.inf))
        self.coast_end = self.end_t + coast
        return JerkProfile(self.end_t, (p, v, 0.0),
                           [(coast, 0.0)] + brake(v, 0.0, r.a_max, r.j_max))

    # ------------------------------------------------------------------ output
    def derivatives(self, t: float) -> Derivatives:
        """(k, k', k'', k''') at t [s]."""
        if t > self.read_to:
            self.read_to = t
        return self._ref(t)

    def _ref(self, t: float) -> Derivatives:
        if not self.starts:
            return self.base.derivatives(t) if self.base is not None else \
                (self.hold, 0.0, 0.0, 0.0)
        if t >= self.end_t:
            assert self.tail is not None
            return self.tail.at(t)
        i = max(bisect.bisect_right(self.starts, t) - 1, 0)
        return evaluate(self.coefs[i], max(t - self.starts[i], 0.0))

    def state(self, t: float) -> str:
        """'idle' (no trajectory yet), 'tracking', 'extrapolating', 'stopping' or
        'stopped' (the stream ran out) at t [s]."""
        if not self.starts:
            return 'idle'
        if t < self.end_t:
            return 'tracking'
        if t < self.coast_end:
            return 'extrapolating'
        assert self.tail is not None
        return 'stopping' if t < self.tail.t_end else 'stopped'

    def trim(self, t: float) -> None:
        """Forget the segments that end before t [s] (a long stream's table stays short;
        t before any time the reference will be read at again)."""
        i = bisect.bisect_right(self.starts, t) - 1
        if i > 0:
            del self.starts[:i]
            del self.coefs[:i]

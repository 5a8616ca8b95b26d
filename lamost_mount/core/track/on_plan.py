"""The trajectory input on an operated drive: the drive's plan, then the client's stream.

With ``operations`` on and ``reference: trajectory``, each axis of the controller follows
a :class:`StreamOnPlan` (a ReferenceSource):

- the drive's program (core/operations/program.py) while the newest plan due is a hold
  (an enable's, a stop's) and during a slew's profile, up to its end (``arrive_s``);
- after the profile, the stream: the trajectories the client holding the drive sends,
  spliced (TrackFollower's rules) onto the plan's target track - the first one joins from
  where that track is, and a jump against it above the tolerance is blended or refused as
  any jump is; before the first, and where a refused one leaves it, the plan's track.
- A new plan (the next slew, a hold) drops the stream of the one before: a client streams
  a field's track once that field's slew is under way (its plan on /mount/plan), and
  points due before the profile ends are ignored (counted late).

The plan's arrival travels with it (a slew's profile end, from the plant's planning); the
holder's name too, so that the stream of any other client is refused with the reason.
"""
from __future__ import annotations

from ..contracts import Derivatives
from ..operations.program import Plan, Program
from .follower import Prepared, Track, TrackFollower, TrackRules, Verdict


class StreamOnPlan:
    """One axis' reference on an operated drive (module doc)."""

    def __init__(self, program: Program, rules: TrackRules) -> None:
        self.program = program
        self.follower = TrackFollower(rules, program.position, base=program)
        self.rules = rules
        self.counters = self.follower.counters
        self.plan: Plan | None = None

    def _plan_at(self, t: float) -> Plan | None:
        """The plan due at t; a new one clears the stream of the one before."""
        now = self.program.current(t)
        plan = None if now is None else now[0]
        if plan is not self.plan:
            self.plan = plan
            self.follower.clear()
        return plan

    def _streaming(self, t: float) -> bool:
        plan = self._plan_at(t)
        return plan is not None and not plan.hold and t >= plan.arrive_ns / 1e9 + \
            plan.start_ns / 1e9

    def derivatives(self, t: float) -> Derivatives:
        """(k, k', k'', k''') at t [s] (module doc)."""
        if self._streaming(t):
            return self.follower.derivatives(t)
        return self.program.derivatives(t)

    # the trajectory input's side (ros/trajectory_input.py), as TrackFollower's
    def prepare(self, new: Track, now: float) -> Prepared | Verdict:
        return self.follower.prepare(new, now)

    def commit(self, now: float, prep: Prepared, start: float | None = None,
               client: str | None = None) -> Verdict:
        """Splice a prepared trajectory at ``now``, not before the current slew's profile
        ends; refused without a slew under way or from a client not holding the drive."""
        plan = self._plan_at(now)
        if plan is None or plan.hold:
            return self.follower.refuse('no_slew', 'no slew under way (the drive holds: '
                                        'slew to the target first)')
        if client is not None and client != plan.client:
            return self.follower.refuse('not_holder', f'client {client!r} does not hold '
                                        f'the drive ({plan.client!r} does)')
        arrive = (plan.start_ns + plan.arrive_ns) / 1e9
        return self.follower.commit(max(now, arrive), prep, start)

    def state(self, t: float) -> str:
        """The stream's state after the slew's profile (TrackFollower.state); 'idle'
        while the plan is followed."""
        return self.follower.state(t) if self._streaming(t) else 'idle'

    def trim(self, t: float) -> None:
        self.follower.trim(t)

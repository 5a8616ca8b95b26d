"""What Operations (commands.py) does: validation, the queue of accepted commands, the
plans, the supervisors' sample, the script, the status records.

Validation of a submission at sample k (the newest sample begun), in this order:
the command's form (known name, axis, client), the arbitration (arbitration.py), each
axis' state (the supervisor's refusal), and for a slew the target's form
(planning.check_target), its plan from the programs' state at t(k_eff) within the
axes' derived limits and soft limits (planning.slew_plan), and the plan against the
supervisor's stopping zone of the soft limits from its start to CHECK_HORIZON_S
beyond its last point (a plan the supervisor would stop is refused). The first
reason refuses the command; the refused axes' status shows it (``last_refusal``).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from ..control.axis_limits import limits_from_scenario
from ..units import arcsec_to_rad
from .arbitration import Arbiter
from .messages import COMMANDS, Command, LogEntry, Verdict, accept, refuse, sample_ns
from .planning import check_target, slew_plan
from .program import Plan, Program, hold_plan
from .script import Entry, Script, parse
from .status import AxisStatus
from .supervisor import AxisSupervisor, SlewRecord
from .targets import star_bases, star_target, star_tracks

#: how far beyond a plan's last point its extrapolation is checked [s]
CHECK_HORIZON_S = 60.0
#: step of that check within the plan's points, and beyond them [s]
CHECK_STEP_S, HORIZON_STEP_S = 0.01, 0.5
#: a command's queue entry: (k_eff, command, its plan)
Queued = tuple[int, Command, Plan | None]


class Engine:
    """The state of a drive's operations (see Operations)."""

    def __init__(self, sc: Any, plants: Sequence[Any], timing: str) -> None:
        self.sc = sc
        self.axes: tuple[str, ...] = tuple(sc.axis_names)
        if len(plants) != len(self.axes):
            raise ValueError(f'operations: one plant per axis {self.axes}, got {len(plants)}')
        self.rate, self.ts = float(sc.rate_hz), float(sc.ts)
        theta0 = arcsec_to_rad(sc.initial_position_arcsec)
        self.programs = {a: Program(a, self.rate, theta0) for a in self.axes}
        axis_sc = sc.axis_scenarios()
        self.limits = [limits_from_scenario(s) for s in axis_sc]
        self.supervisors = [AxisSupervisor(s, p, self.programs[a], lim)
                            for s, p, a, lim in zip(axis_sc, plants, self.axes, self.limits)]
        self.arbiter = Arbiter(sc.operations_holder)
        self.lead = int(sc.operations_lead_samples) if timing == 'realtime' else 1
        self.k = -1
        self.queue: list[Queued] = []
        self.log: list[LogEntry] = []
        self.script = Script(parse(sc.operations_script, self.rate))
        self._star: tuple[dict[str, Any], dict[str, float]] | None = None
        self._last: list[AxisStatus | None] = [None] * len(self.axes)
        self.changed = True

    # ------------------------------------------------------------------ submissions
    def submit(self, command: Command, star: bool = False) -> Verdict:
        k_eff = self.k + self.lead
        plan: Plan | None = None
        try:
            if star:
                command = self._with_star(command, k_eff)
            verdict, plan = self._check(command, k_eff)
        except ValueError as exc:
            verdict = refuse(str(exc))
        self.log.append(LogEntry(self.k, verdict.k_eff, command.client, command, verdict))
        if not verdict.accepted:
            said = verdict.reason                  # the status names the command once
            if not said.startswith(f'{command.name}:'):
                said = f'{command.name}: {said}'
            for i in self._indices(command):
                self.supervisors[i].last_refusal = said
            self.changed = True
            return verdict
        if command.name in ('take_control', 'release_control'):
            self.arbiter.apply(command)
        else:
            self.queue.append((k_eff, command, plan))
            if plan is not None:
                for joint in plan.joints:
                    self.programs[joint].add(plan)
        return verdict

    def _indices(self, command: Command) -> list[int]:
        if command.target is not None:
            return [self.axes.index(j) for j in command.target.joints if j in self.axes]
        if command.axis in self.axes:
            return [self.axes.index(command.axis)]
        return list(range(len(self.axes))) if command.axis is None else []

    def _with_star(self, command: Command, k_eff: int) -> Command:
        if self._star is None:
            self._star = (star_tracks(self.sc), star_bases(self.sc))
        tracks, bases = self._star
        target = star_target(k_eff, self.rate, tracks, bases, self.axes)
        return Command(command.name, command.axis, command.client, target)

    def _check(self, command: Command, k_eff: int) -> tuple[Verdict, Plan | None]:
        """The verdict on a command taking effect at k_eff, and a slew's plan."""
        if command.name not in COMMANDS:
            return refuse(f"unknown command {command.name!r} (one of {', '.join(COMMANDS)})"), None
        if command.axis is not None and command.axis not in self.axes:
            return refuse(f'unknown axis {command.axis!r} (the drive has {list(self.axes)})'), None
        if not isinstance(command.client, str) or not command.client:
            return refuse('a command needs its client'), None
        why = self.arbiter.refusal(command)
        if why is None and command.name == 'jog' and command.axis is None:
            why = 'a jog names its axis'
        if why is None and command.name == 'slew':
            if command.target is None:
                return refuse('a slew needs its target'), None
            why = check_target(command.target, self.axes)
        for i in [] if why is not None else self._indices(command):
            why = why or self._axis_refusal(i, command)
        if why is not None:
            return refuse(why), None
        if command.name != 'slew':
            return accept(k_eff), None
        return self._plan(command, k_eff)

    def _axis_refusal(self, i: int, command: Command) -> str | None:
        if command.name in ('take_control', 'release_control'):
            return None
        why = self.supervisors[i].refusal(command.name, command.velocity, command.duration_s)
        return None if why is None else f'{self.axes[i]}: {why}'

    def _plan(self, command: Command, k_eff: int) -> tuple[Verdict, Plan | None]:
        target = command.target
        assert target is not None
        start_ns = sample_ns(k_eff, self.rate)
        idx = [self.axes.index(j) for j in target.joints]
        states = [self.programs[j].derivatives(k_eff * self.ts) for j in target.joints]
        sups = [self.supervisors[i] for i in idx]
        try:
            plan, _ = slew_plan(k_eff, start_ns, target, states,
                                [self.limits[i] for i in idx], [s.soft for s in sups])
        except ValueError as exc:
            if 'travel range' not in str(exc):
                raise
            raise ValueError(f'{exc}: the soft limits (soft_limit_min_deg, '
                             'soft_limit_max_deg)') from None
        why = self._zone(plan, sups)
        if why:
            return refuse(why), None
        return accept(k_eff), replace(plan, client=command.client)

    def _zone(self, plan: Plan, sups: Sequence[AxisSupervisor]) -> str | None:
        """Why the plan would bring an axis into the supervisor's stopping zone of a
        soft limit, or None."""
        t0 = plan.start_ns / 1e9
        end = plan.times_ns[-1] / 1e9
        n = int(math.ceil(end / CHECK_STEP_S))
        times = [i * CHECK_STEP_S for i in range(n + 1)]
        times += [end + (i + 1) * HORIZON_STEP_S
                  for i in range(int(CHECK_HORIZON_S / HORIZON_STEP_S))]
        for joint, sup in zip(plan.joints, sups):
            track = plan.track(joint)
            for tau in times:
                p, v, _, _ = track.derivatives(t0 + tau)
                side = sup.soft_side(p, v)
                if side or not sup.soft[0] < p < sup.soft[1]:
                    return (f'{joint}: the plan reaches {math.degrees(p):.4f} deg at '
                            f'{math.degrees(v):.4g} deg/s, {tau:.3f} s after its start: '
                            f'within the stopping distance of the '
                            f'{"upper" if p > sum(sup.soft) / 2 else "lower"} soft limit '
                            f'[{math.degrees(sup.soft[0]):g}, {math.degrees(sup.soft[1]):g}] deg')
        return None

    # ------------------------------------------------------------------ per sample
    def begin_sample(self, k: int, positions: Sequence[float],
                     velocities: Sequence[float]) -> list[Plan]:
        if k <= self.k:
            raise ValueError(f'operations: sample {k} after sample {self.k}')
        self.k, t = int(k), k * self.ts
        plans: list[Plan] = []
        holds: list[int] = []
        due = [q for q in self.queue if q[0] <= k]
        self.queue = [q for q in self.queue if q[0] > k]
        for _, command, plan in due:
            holds += self._take(command, plan, plans)
        if holds:
            hold = hold_plan(k, sample_ns(k, self.rate), [self.axes[i] for i in holds],
                             [positions[i] for i in holds])
            for joint in hold.joints:
                self.programs[joint].add(hold)
            plans.append(hold)
        for sup, pos, vel in zip(self.supervisors, positions, velocities):
            sup.observe(k, t, float(pos), float(vel))
        for entry in self.script.due(k):
            self._submit_entry(entry)
        return plans

    def _submit_entry(self, entry: Entry) -> None:
        self.submit(entry.command, entry.star)

    def _take(self, command: Command, plan: Plan | None, plans: list[Plan]) -> list[int]:
        """Apply a command due now; the axes it enables (a hold plan is due for them)."""
        if plan is not None:
            plans.append(plan)
            for joint in plan.joints:
                sup = self.supervisors[self.axes.index(joint)]
                sup.slew_started(plan.k_eff, plan.start_ns / 1e9,
                                 (plan.start_ns + plan.arrive_ns) / 1e9)
            return []
        enabled = []
        for i in self._indices(command):
            sup = self.supervisors[i]
            before = sup.mode
            sup.do(command.name, command.velocity, command.duration_s)
            if command.name == 'enable' and sup.mode != before:
                enabled.append(i)
        return enabled

    # ------------------------------------------------------------------ reports
    def status(self) -> list[AxisStatus]:
        records = [s.status() for s in self.supervisors]
        self.changed = False
        self._last = list(records)
        return records

    def poll_changed(self) -> bool:
        """Whether a record differs from the last one :meth:`status` gave."""
        if not self.changed:
            self.changed = any(not s.status().same(last)
                               for s, last in zip(self.supervisors, self._last))
        return self.changed

    def slews(self, axis: str) -> list[SlewRecord]:
        return self.supervisors[self.axes.index(axis)].slews

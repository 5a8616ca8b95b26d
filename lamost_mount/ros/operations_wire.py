"""The drive operations' messages: trajectory_msgs/JointTrajectory <-> the core's
Target (a slew on /mount/slew), jog (/mount/jog) and Plan (/mount/plan), exactly.

Times are integer nanoseconds both ways: ``time_from_start`` (sec, nanosec) ->
``sec * 10**9 + nanosec``, ``header.stamp`` likewise; floats pass unchanged (float64
on the wire). A plan travels with ``header.stamp`` = t(k_eff) = ``start_ns`` and
``header.frame_id`` = 'SEQ ARRIVE CLIENT': its sequence number in the plant (1, 2, ...:
what the controller acknowledges on /mount/plan/ack), ``arrive_ns`` (the end of a slew's
profile from the start [ns]: where a client's stream takes over) and the client that
commanded it (none for a hold); every point carries positions, velocities and
accelerations of every joint. The sample k_eff is the stamp's sample (``start_ns`` =
round(k_eff * 1e9 / rate_hz) is exact both ways).
"""
from __future__ import annotations

from typing import Any

from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..core.operations.commands import NS_PER_S, Command, Target, TrackPoint
from ..core.operations.program import Plan, Program
from ..core.units import arcsec_to_rad

#: the client of a command that names none (a service call, a slew whose
#: header.frame_id is empty)
ROS_CLIENT = 'ros'


def ns_of(t: Any) -> int:
    """builtin_interfaces Time or Duration -> integer ns."""
    return int(t.sec) * NS_PER_S + int(t.nanosec)


def set_ns(t: Any, ns: int) -> Any:
    """Integer ns (>= 0) into a builtin_interfaces Time or Duration."""
    t.sec, t.nanosec = divmod(int(ns), NS_PER_S)
    return t


def client_of(msg: JointTrajectory) -> str:
    """The client a trajectory command names: its header.frame_id ('' -> 'ros')."""
    return msg.header.frame_id or ROS_CLIENT


def target_of(msg: JointTrajectory, zeros: dict[str, float] | None = None) -> Target:
    """A /mount/slew message as the core's Target (JointTrajectory semantics: a zero
    stamp is the sample the slew takes effect at); ``zeros``: per joint the absolute
    angle of its encoder angle 0 [rad], taken off the message's absolute positions (an
    unknown joint keeps its value: the core refuses it by name)."""
    off = [(zeros or {}).get(j, 0.0) for j in msg.joint_names]
    points = tuple(TrackPoint(ns_of(p.time_from_start),
                              tuple(float(x) - (off[i] if i < len(off) else 0.0)
                                    for i, x in enumerate(p.positions)),
                              tuple(float(x) for x in p.velocities),
                              tuple(float(x) for x in p.accelerations))
                   for p in msg.points)
    return Target(tuple(msg.joint_names), points, ns_of(msg.header.stamp))


def slew_command(msg: JointTrajectory, zeros: dict[str, float] | None = None) -> Command:
    return Command('slew', None, client_of(msg), target_of(msg, zeros))


def jog_command(msg: JointTrajectory) -> Command:
    """/mount/jog: one joint, one point, velocities[0] [rad/s, load side] for
    time_from_start; anything else is refused by the core with its reason (an empty
    message gives an unknown axis)."""
    joint = msg.joint_names[0] if len(msg.joint_names) == 1 else ''
    point = msg.points[0] if len(msg.points) == 1 else None
    velocity = float(point.velocities[0]) if point is not None and len(point.velocities) == 1 \
        else float('nan')
    duration = ns_of(point.time_from_start) / NS_PER_S if point is not None else 0.0
    return Command('jog', joint, client_of(msg), velocity=velocity, duration_s=duration)


def plan_message(plan: Plan, seq: int, msg: JointTrajectory | None = None) -> JointTrajectory:
    """A plan as its /mount/plan message (module doc)."""
    msg = JointTrajectory() if msg is None else msg
    set_ns(msg.header.stamp, plan.start_ns)
    msg.header.frame_id = f'{int(seq)} {int(plan.arrive_ns)} {plan.client}'.rstrip()
    msg.joint_names = list(plan.joints)
    msg.points = [set_point(JointTrajectoryPoint(), t, p, v, a)
                  for t, p, v, a in zip(plan.times_ns, plan.positions, plan.velocities,
                                        plan.accelerations)]
    return msg


def set_point(pt: JointTrajectoryPoint, t_ns: int, p: Any, v: Any,
              a: Any) -> JointTrajectoryPoint:
    set_ns(pt.time_from_start, t_ns)
    pt.positions, pt.velocities, pt.accelerations = list(p), list(v), list(a)
    return pt


def plan_of(msg: JointTrajectory, rate_hz: float) -> tuple[int, Plan]:
    """A /mount/plan message as (its sequence number, the Plan); ValueError if it is
    not one."""
    start = ns_of(msg.header.stamp)
    k_eff = int(round(start * float(rate_hz) / 1e9))
    n = len(msg.joint_names)
    if not msg.points or any(len(p.positions) != n or len(p.velocities) != n
                             or len(p.accelerations) != n for p in msg.points):
        raise ValueError('plan: every point needs a position, velocity and acceleration '
                         'per joint')
    parts = msg.header.frame_id.split(' ', 2) if msg.header.frame_id else []
    seq, arrive, client = parts + ['0', '0', ''][len(parts):]
    plan = Plan(k_eff, start, tuple(msg.joint_names),
                tuple(ns_of(p.time_from_start) for p in msg.points),
                tuple(tuple(float(x) for x in p.positions) for p in msg.points),
                tuple(tuple(float(x) for x in p.velocities) for p in msg.points),
                tuple(tuple(float(x) for x in p.accelerations) for p in msg.points),
                int(arrive or 0), client)
    return int(seq or 0), plan


def operated_programs(sc: Any) -> list[Program | None]:
    """The controller's program per axis (as the offline loop builds them: holding the
    start position before any plan), or Nones without operations."""
    if not sc.operations:
        return [None] * len(sc.axis_names)
    theta0 = arcsec_to_rad(sc.initial_position_arcsec)
    return [Program(a, sc.rate_hz, theta0) for a in sc.axis_names]


def operated_references(sc: Any, programs: list[Program | None]) -> list[Any]:
    """The controller's reference per axis: with operations and ``reference:
    trajectory`` the plan then the client's stream (core/track/on_plan.py), with
    operations alone the program, else None (the scenario's own reference)."""
    if not (sc.operations and sc.reference == 'trajectory'):
        return list(programs)
    from ..core.track.on_plan import StreamOnPlan
    from ..core.track.params import track_rules
    return [StreamOnPlan(p, track_rules(s)) for p, s in zip(programs, sc.axis_scenarios())]

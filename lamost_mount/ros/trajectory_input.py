"""The controller's trajectory input: /mount/trajectory into the axes' followers.

Messages are taken serialised; a short one (a stream's triplet) is decoded and
checked at once, a long one (a table) in a worker thread - decoded, its points and
segments checked (core/track: TrackFollower.prepare) - so that the servo's thread never
waits for it. Either way the trajectory is spliced in (TrackFollower.commit) at the next
sample boundary, in the order the messages came. The controller also publishes the
UTC epoch of graph time 0 on /mount/epoch (latched), from which a client computes
its targets.
"""
from __future__ import annotations

import calendar
import datetime as dt
import sys
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import TimeReference
from trajectory_msgs.msg import JointTrajectory

from ..core.track.follower import Prepared, TrackFollower, Verdict
from ..core.track.on_plan import StreamOnPlan
from ..core.track.params import axis_zero
from ..core.track.parse import Message, TrajectoryRefused, tracks
from .interfaces import profile
from .operations_wire import ROS_CLIENT
from .messages import TOPICS

#: a message longer than this [bytes] is decoded and checked in the worker thread
INLINE_BYTES = 16384
#: the interpreter's thread switch interval while a worker may decode [s]
SWITCH_S = 1e-4


def utc_ns(iso: str) -> int:
    """Nanoseconds since 1970 (UTC) of an ISO instant ('2026-12-16T13:00:00')."""
    t = dt.datetime.fromisoformat(iso.replace('Z', '+00:00'))
    if t.tzinfo is not None:
        t = t.astimezone(dt.timezone.utc).replace(tzinfo=None)
    return calendar.timegm(t.timetuple()) * 1_000_000_000 + t.microsecond * 1000


def message_of(data: bytes) -> Message:
    """The fields of a serialised JointTrajectory (SI)."""
    msg = deserialize_message(data, JointTrajectory)
    pts = msg.points
    return Message(
        client=msg.header.frame_id or ROS_CLIENT,
        joints=list(msg.joint_names),
        stamp_s=msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
        tfs=[p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in pts],
        positions=[list(p.positions) for p in pts],
        velocities=[list(p.velocities) for p in pts],
        accelerations=[list(p.accelerations) for p in pts])


class TrajectoryInput:
    """The trajectory input of a controller node (module doc); ``followers``: the
    axes' references, in the order of ``scenarios`` (the axes' scenarios); None when
    the reference is not 'trajectory' (every message is refused). ``operated``: the
    followers are StreamOnPlan (core/track/on_plan.py): a trajectory names its client
    (header.frame_id, '' for 'ros'), and only the drive's holder is followed."""

    def __init__(self, node: Any, scenarios: list[Any],
                 followers: list[TrackFollower] | list[StreamOnPlan] | None,
                 operated: bool = False) -> None:
        self.node = node
        self.operated = operated
        self.axes = [s.axis for s in scenarios]
        self.zeros = [axis_zero(s) for s in scenarios]
        self.followers = followers or []
        sc = scenarios[0]
        self.partial, self.window = sc.track_partial_joints, sc.track_clock_window_s
        self.now = 0.0                           # the newest sample's time [s]
        self.sampled = False                     # a sample came (before: none computed)
        self.queue: deque[Future[Any]] = deque()
        self.pool = ThreadPoolExecutor(1, thread_name_prefix='trajectory')
        if self.followers:
            # the worker holds the interpreter at most this long before the servo's
            # thread may take it back (Python's default: 5 ms, five samples at 1 kHz)
            sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_S))
        self.stats = dict(trajectories=0, trajectories_refused=0)
        self.states = ['idle'] * len(self.axes)  # each axis' state at the newest sample
        self.changes = [dict(stopped=0, resumed=0) for _ in self.axes]
        self.last_refusal = ''
        node.create_subscription(JointTrajectory, TOPICS['trajectory'], self._on_message,
                                 profile('DATA_QOS'), raw=True)
        pub = node.create_publisher(TimeReference, TOPICS['epoch'], profile('LATCHED_QOS'))
        epoch = TimeReference(source='lamost_mount graph time 0 (star_start_utc)')
        epoch.time_ref.sec, epoch.time_ref.nanosec = divmod(utc_ns(sc.star_start_utc),
                                                            1_000_000_000)
        pub.publish(epoch)
        self._pub_epoch = pub

    def _on_message(self, data: bytes) -> None:
        now = self.now
        if len(data) > INLINE_BYTES:
            self.queue.append(self.pool.submit(self._prepare, data, now))
            return
        done: Future[Any] = Future()
        done.set_result(self._prepare(data, now))
        self.queue.append(done)
        if not self.sampled:                     # before the first sample: taken now
            self._take_ready()

    def _prepare(self, data: bytes, now: float) -> Any:
        """(start, {axis: Prepared}) or the reason it was refused."""
        if not self.followers:
            return "the controller's reference is not 'trajectory'"
        try:
            msg = message_of(data)
            start, by_axis = tracks(msg, self.axes, self.zeros, now, self.partial,
                                    self.window)
        except (TrajectoryRefused, ValueError, TypeError) as exc:
            return str(exc)
        out = {}
        for axis, tr in by_axis.items():
            prep = self.followers[self.axes.index(axis)].prepare(tr, now)
            if isinstance(prep, Verdict):
                return f'{axis}: {prep.reason}'
            out[axis] = prep
        return start, out, msg.client

    def at_sample(self, idx: int, ts: float) -> None:
        """Sample idx is the newest: splice in what is ready, in order; report the
        axes' changes of state (the stream ran out, stopped, followed again)."""
        self.now, self.sampled = idx * ts, True
        self._take_ready()
        for i, f in enumerate(self.followers):
            state = f.state(self.now)
            if state != self.states[i]:
                self._changed(i, self.states[i], state)
                self.states[i] = state

    def _take_ready(self) -> None:
        while self.queue and self.queue[0].done():
            self._commit(self.queue.popleft().result())

    def _changed(self, i: int, old: str, new: str) -> None:
        axis, rules = self.axes[i], self.followers[i].rules
        if new == 'extrapolating':
            self.node.log('trajectory', 'warning', f'{axis}: the trajectory ran out at '
                          f'{self.now:.3f} s: its last velocity for at most '
                          f'{rules.extrapolation_s:g} s, then a stop')
        elif new == 'stopped':
            self.changes[i]['stopped'] += 1
            self.node.log('trajectory', 'warning', f'{axis}: stopped at {self.now:.3f} s, '
                          'no trajectory: holding until one comes')
        elif new == 'tracking' and old != 'idle':
            self.changes[i]['resumed'] += 1
            self.node.log('trajectory', 'info', f'{axis}: following a trajectory again '
                          f'at {self.now:.3f} s')

    def _commit(self, ready: Any) -> None:
        self.stats['trajectories'] += 1
        if isinstance(ready, str):
            self._refused(ready)
            return
        start, by_axis, client = ready
        for axis, prep in by_axis.items():
            assert isinstance(prep, Prepared)
            f = self.followers[self.axes.index(axis)]
            verdict = f.commit(self.now, prep, start, client) if isinstance(
                f, StreamOnPlan) else f.commit(self.now, prep, start)
            if not verdict.accepted:
                self._refused(f'{axis}: {verdict.reason}')
        for f in self.followers:
            f.trim(self.now - 1.0)

    def _refused(self, why: str) -> None:
        self.stats['trajectories_refused'] += 1
        self.last_refusal = why
        self.node.log('trajectory', 'warning', f'refused a trajectory: {why}')

    def status(self) -> dict[str, Any]:
        """For /diagnostics: the counts, the last refusal, each axis' state (before
        the first sample a table checked in the worker is taken here)."""
        if not self.sampled:
            self._take_ready()
        out: dict[str, Any] = dict(self.stats, last_trajectory_refusal=self.last_refusal)
        for axis, f in zip(self.axes, self.followers):
            c = f.counters
            out[f'{axis}_track_state'] = f.state(self.now)
            out[f'{axis}_track_ignored_late'] = c.ignored_late
            out[f'{axis}_track_short_notice'] = c.short_notice
            out[f'{axis}_track_stops'] = self.changes[self.axes.index(axis)]['stopped']
            out[f'{axis}_track_resumes'] = self.changes[self.axes.index(axis)]['resumed']
        return out

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)

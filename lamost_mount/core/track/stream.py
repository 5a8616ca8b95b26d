"""A TCS's stream of a track as messages, and an offline run fed the same messages.

:func:`stream_messages` is what a telescope control system sends for a track: points of
every axis every ``1 / rate_hz`` s of graph time, absolute angles (each axis' zero plus
the track) with velocities, the first ``ahead_s`` of them in one opening message (sent
before the graph's time runs), then one point per message, each sent ``ahead_s`` before
it is due (:func:`send_time`). :func:`feed` gives them, in order, to followers
(TrackFollower) as the controller's trajectory input would: decoded with the same rules
(parse.tracks), spliced in. A follower splices a stream point onto the previous one
whenever the point arrives before the reference was read past the previous point (its
send-ahead less one period), so an offline run fed this list and a lockstep graph that
receives it in time follow the same reference, bit for bit.
"""
from __future__ import annotations

from collections.abc import Sequence

from ..contracts import ReferenceSource
from .follower import TrackFollower
from .parse import Message, tracks


def point_times(duration_s: float, rate_hz: float) -> list[float]:
    """The points' graph times [s]: i / rate_hz for i = 1 .. beyond the run's end."""
    n = int(duration_s * rate_hz) + 2
    return [i / rate_hz for i in range(1, n + 1)]


def stream_messages(refs: Sequence[ReferenceSource], zeros: Sequence[float],
                    joints: Sequence[str], duration_s: float, rate_hz: float = 20.0,
                    ahead_s: float = 0.3) -> list[Message]:
    """The stream of the axes' references ``refs`` (encoder angles, as the controller
    follows them) as messages in absolute angles (module doc)."""
    times = point_times(duration_s, rate_hz)
    opening = max(1, int(round(ahead_s * rate_hz)))
    groups = [times[:opening]] + [[t] for t in times[opening:]]
    out = []
    for group in groups:
        d = [[ref.derivatives(t) for ref in refs] for t in group]
        out.append(Message(
            joints=tuple(joints), stamp_s=group[0],
            tfs=[t - group[0] for t in group],
            positions=[[z + x[0] for z, x in zip(zeros, row)] for row in d],
            velocities=[[x[1] for x in row] for row in d], accelerations=[[] for _ in d]))
    return out


def send_time(msg: Message, ahead_s: float) -> float:
    """When a client sends the message [s of graph time] (the opening: before 0)."""
    return msg.stamp_s + msg.tfs[-1] - ahead_s if len(msg.tfs) == 1 else -1.0


def feed(followers: Sequence[TrackFollower], messages: Sequence[Message],
         axes: Sequence[str], zeros: Sequence[float]) -> int:
    """Give the messages, in order, to the axes' followers as the trajectory input does
    when each arrives in time; returns how many were refused (any refusal: the run is not
    the graph's twin)."""
    refused = 0
    for msg in messages:
        start, by_axis = tracks(msg, axes, zeros, 0.0)
        for axis, tr in by_axis.items():
            if not followers[list(axes).index(axis)].offer(0.0, tr, start).accepted:
                refused += 1
    return refused

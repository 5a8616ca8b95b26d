"""A trajectory message's content as the axes' tracks, by the joint trajectory
controller's rules (what a ``trajectory_msgs/JointTrajectory`` holds, without ROS).

The message names its joints (any order, each once), its start (the header's stamp,
graph time; 0: on receipt) and its points (time_from_start strictly increasing, every
joint's position, and every joint's velocity or none, every joint's acceleration or
none). Positions are absolute axis angles [rad]: the azimuth from north through east
on the cable wrap (continuous, not folded into 0..2 pi), the altitude above the
horizon; the follower works in the axis' encoder angle, the absolute angle less the
axis' zero (``azimuth_start_deg`` / ``altitude_start_deg``: where the axis is at t = 0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .follower import Track


class TrajectoryRefused(ValueError):
    """The message breaks a rule; the text says which."""


@dataclass(frozen=True)
class Message:
    """The fields of a trajectory message (SI; absolute angles)."""

    joints: Sequence[str]
    stamp_s: float                       #: graph time of its start; 0: on receipt
    tfs: Sequence[float]                 #: each point's time from the start [s]
    positions: Sequence[Sequence[float]]
    velocities: Sequence[Sequence[float]]
    accelerations: Sequence[Sequence[float]]
    client: str = ''                     #: who sent it (header.frame_id; '' for 'ros')


def tracks(msg: Message, axes: Sequence[str], zeros: Sequence[float], now: float,
           partial: bool = False, clock_window_s: float = 86400.0
           ) -> tuple[float, dict[str, Track]]:
    """(start [s], {axis: Track}) of a message received when ``now`` [s] is the newest
    sample's time; ``zeros`` [rad]: each axis' zero. Raises TrajectoryRefused."""
    joints = list(msg.joints)
    if not msg.tfs:
        raise TrajectoryRefused('empty trajectory (no points)')
    unknown = [j for j in joints if j not in axes]
    if unknown or len(set(joints)) != len(joints):
        raise TrajectoryRefused(f'joints {joints}: unknown or repeated (the axes: {list(axes)})')
    if not partial and set(joints) != set(axes):
        raise TrajectoryRefused(f'joints {joints}: every axis must be named {list(axes)} '
                                '(track_partial_joints allows fewer)')
    if not math.isfinite(msg.stamp_s) or abs(msg.stamp_s - now) > clock_window_s:
        raise TrajectoryRefused(f'stamp {msg.stamp_s!r} s is not graph time (now {now:.3f} s): '
                                'another clock?')
    start = now if msg.stamp_s == 0.0 else msg.stamp_s
    t = start + np.asarray(msg.tfs, dtype=float)
    if not np.all(np.diff(t) > 0.0):
        raise TrajectoryRefused('time_from_start not strictly increasing')
    n = len(joints)
    p = _table(msg.positions, n, len(t), 'positions', required=True)
    v = _table(msg.velocities, n, len(t), 'velocities')
    a = _table(msg.accelerations, n, len(t), 'accelerations')
    out = {}
    for i, joint in enumerate(joints):
        zero = zeros[list(axes).index(joint)]
        out[joint] = Track(t, p[:, i] - zero, v[:, i], a[:, i])
    return start, out


def _table(rows: Sequence[Sequence[float]], n: int, m: int, name: str,
           required: bool = False) -> np.ndarray:
    """The (points, joints) array of a field: every point with n values, or (not
    required) every point with none (NaN)."""
    sizes = {len(r) for r in rows}
    if not required and sizes <= {0}:
        return np.full((m, n), math.nan)
    if len(rows) != m or sizes != {n}:
        raise TrajectoryRefused(f'{name}: every point needs {n} values'
                                + ('' if required else ' or none'))
    return np.asarray(rows, dtype=float).reshape(m, n)

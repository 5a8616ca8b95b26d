"""A TCS's stream replayed into the lockstep graph: a field's exposure offline on the
stream (``lamost-mount-night --stream``) and the graph fed the same messages give the same
figures, bit for bit.

    python -m lamost_mount.tools.bench.replay [--plan config/nights/short.yaml] [--field 1]

The field's exposure scenario with ``reference: trajectory`` (core/loop/night.py's
exposure_run): offline each axis' trajectory input is fed the stream's messages
(core/track/stream.py) and the fast loop runs; in the graph a client process publishes
the same messages on /mount/trajectory - the opening before the graph's time runs, then
each ``ahead`` before its point is due on /clock - and the launcher scores the run.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time
from typing import Any

from ..cli import load_scenario, machine    # (first: the configuration before core/track)
from ...core.loop.night import STREAM_AHEAD_S, exposure_run, field_jobs, night_limits
from ...core.sky.night import load_plan, schedule
from ...core.track.parse import Message
from ...core.track.stream import send_time
from .tcs import beside_client

ROOT = os.path.join(os.path.dirname(__file__), '..', '..', '..')
BASE = os.path.join(ROOT, 'config', 'operations.yaml')
PLAN = os.path.join(ROOT, 'config', 'nights', 'short.yaml')
#: figures compared (the launcher's and the offline run's, per axis)
FIGURES = ('position_error_rms_arcsec', 'position_error_max_arcsec')


def field_job(plan_path: str, index: int) -> Any:
    """The job of the plan's field ``index`` (0-based) with its exposure on the stream."""
    base = load_scenario(BASE)
    plan = load_plan(plan_path)
    jobs = field_jobs(base, plan, schedule(plan, night_limits(base)), stream=True)
    return jobs[index]


def offline(job: Any) -> tuple[Any, list[Message], dict[str, dict[str, float]]]:
    """(the exposure's scenario, the stream's messages, the offline figures per axis)."""
    from ...core.loop.servo import simulate
    sc, refs, messages = exposure_run(job)
    figs = {}
    for sc_axis, ref in zip(sc.axis_scenarios(), refs):
        m, _ = simulate(sc_axis, reference_obj=ref, engine=job.engine)
        figs[sc_axis.axis] = {k: m[k] for k in FIGURES}
    return sc, messages, figs


def in_graph(sc: Any, messages: list[Message], domain: int) -> dict[str, Any]:
    """The lockstep graph of the exposure fed the messages by a client process: the
    launcher's metrics (and the client's output under 'client')."""
    with tempfile.NamedTemporaryFile('w', suffix='.json', delete=False) as fh:
        json.dump([dataclasses.asdict(m) for m in messages], fh)
    try:
        m, out, err, code = beside_client(
            [sys.executable, '-m', 'lamost_mount.tools.bench.replay', '--publish', fh.name],
            sc.replace(mode='lockstep'), domain)
    finally:
        os.unlink(fh.name)
    m['client'] = (code, out, err)
    return m


def publish(path: str) -> int:
    """The client: the messages of ``path`` on /mount/trajectory, timed on /clock."""
    import rclpy
    from rosgraph_msgs.msg import Clock
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from ...ros.interfaces import profile
    from ...ros.messages import TOPICS
    from ...ros.operations_wire import set_ns
    with open(path, encoding='utf-8') as fh:
        messages = [Message(**m) for m in json.load(fh)]
    rclpy.init()
    node = rclpy.create_node('tcs_replay')
    now: list[float] = []
    node.create_subscription(Clock, '/clock', lambda c: now.append(
        c.clock.sec + c.clock.nanosec * 1e-9), profile('CLOCK_QOS'))
    pub = node.create_publisher(JointTrajectory, TOPICS['trajectory'], profile('DATA_QOS'))

    def wire(m: Message) -> JointTrajectory:
        msg = JointTrajectory(joint_names=list(m.joints))
        set_ns(msg.header.stamp, round(m.stamp_s * 1e9))
        for tfs, p, v in zip(m.tfs, m.positions, m.velocities):
            pt = JointTrajectoryPoint(positions=list(p), velocities=list(v))
            set_ns(pt.time_from_start, round(tfs * 1e9))
            msg.points.append(pt)
        return msg
    try:
        return _send(node, pub, [(send_time(m, STREAM_AHEAD_S), wire(m)) for m in messages],
                     now)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _send(node: Any, pub: Any, timed: list[tuple[float, Any]], now: list[float]) -> int:
    """Publish each message once graph time reaches its send time (the opening at once
    when the controller's reader is matched)."""
    import rclpy
    end = time.monotonic() + 30.0
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)                    # a reader just matched may miss the first samples
    sent, seen = 0, (None, time.monotonic())
    while sent < len(timed):
        rclpy.spin_once(node, timeout_sec=0.002)
        t = now[-1] if now else -1.0
        while sent < len(timed) and timed[sent][0] <= t:
            pub.publish(timed[sent][1])
            sent += 1
        if t != seen[0]:
            seen = (t, time.monotonic())
        elif time.monotonic() - seen[1] > (60.0 if t < 0 else 3.0):
            break
    print(f'tcs_replay: {sent} of {len(timed)} messages sent', flush=True)
    return 0 if sent == len(timed) else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--plan', default=PLAN)
    ap.add_argument('--field', type=int, default=1, help='the field (1: the first)')
    ap.add_argument('--domain', type=int, default=63)
    ap.add_argument('--publish', help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.publish:
        return publish(args.publish)
    job = field_job(args.plan, args.field - 1)
    sc, messages, figs = offline(job)
    m = in_graph(sc, messages, args.domain)
    print(f'# {machine()}; {job.visit.field.name}, {sc.duration_s:g} s, {sc.rate_hz:g} Hz, '
          f'{len(messages)} messages')
    for axis, fig in figs.items():
        graph = {k: m['axes'][axis][k] for k in FIGURES}
        print(f'{axis}: offline {fig}, graph {graph}, equal: {graph == fig}')
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""A telescope control system running a night of fields on the operated mount
(docs/night.md, "In the graph"): take control, enable, and per field: slew onto its
track, stream the track at ``--rate`` once the slew's profile nears its end, wait for
in position, expose, next field; then stop, disable and release control.

Plain rclpy and the documented topics and services (docs/topics.md): /mount/epoch,
/clock or /mount/time_reference (graph time), /mount/take_control, /mount/enable,
/mount/stop, /mount/release_control (std_srvs), /mount/slew and /mount/trajectory
(JointTrajectory, absolute angles), /mount/plan (when the slew's profile ends),
/mount/status (in position). The night's plan and its schedule (which fields, the
azimuth turn of each) come from core/sky/night.py, the tracks from astropy.

    python examples/tcs_night.py config/nights/xinglong_winter.yaml --fields 3 \\
        --exposure-s 10 --print-launch        # the launcher's settings for this night
    lamost-mount-launch --config config/operations.yaml --set reference=trajectory \\
        --set "operations_script=''" --set "operations_holder=''" SETTINGS... &
    python examples/tcs_night.py config/nights/xinglong_winter.yaml --fields 3 --exposure-s 10
"""
import argparse
import dataclasses
import math
import random
import sys
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from lamost_mount.core.sky.astrometry import altaz
from lamost_mount.core.sky.night import load_plan, schedule
from tcs_stream import STREAM, GraphTime, epoch_of, wait_for_reader

class Aborted(RuntimeError):
    """The night cannot go on (the reason)."""


LATCHED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
JOINTS = ['azimuth', 'altitude']
#: the track's table step [s]; the slew's target points every KNOT_S; the slew's target
#: covers this long beyond the exposure [s]
STEP_S, KNOT_S, MARGIN_S = 0.1, 1.0, 30.0
#: the client's spin period [s]; the plant's status comes at least every second: silent
#: this long, the graph is gone
SPIN_S, SILENT_S = 0.01, 5.0


class FieldTrack:
    """A field's absolute azimuth (on the schedule's cable-wrap turn) and altitude [rad]
    from graph time t0 to t1, with velocities and accelerations."""

    def __init__(self, plan, visit, t0, t1):
        self.t = np.arange(t0 - 2 * STEP_S, t1 + 2 * STEP_S, STEP_S)
        az, alt = altaz(plan.start_utc, self.t, visit.field.ra_deg, visit.field.dec_deg,
                        plan.site)
        at_start = float(np.interp(visit.start_s, self.t, az)) if \
            self.t[0] <= visit.start_s <= self.t[-1] else float(az[0])
        turn = round((math.radians(visit.az_deg[0]) - at_start) / (2 * math.pi))
        self.x = [np.asarray(az) + 2 * math.pi * turn, np.asarray(alt)]

    def at(self, t):
        """(positions, velocities, accelerations) of both axes at graph time t."""
        h = STEP_S
        p = [float(np.interp(t, self.t, x)) for x in self.x]
        m = [float(np.interp(t - h, self.t, x)) for x in self.x]
        q = [float(np.interp(t + h, self.t, x)) for x in self.x]
        return p, [(b - a) / (2 * h) for a, b in zip(m, q)], \
            [(b - 2 * c + a) / (h * h) for a, b, c in zip(m, q, p)]


def set_time(field, seconds):
    field.sec = int(math.floor(seconds))
    field.nanosec = min(int(round((seconds - field.sec) * 1e9)), 999_999_999)


def trajectory(start, times, track, offset_s=0.0, accelerations=False):
    """A JointTrajectory from ``start`` [s of graph time] with the track's points at
    ``times``; the track read ``offset_s`` off (a client clock's error)."""
    msg = JointTrajectory(joint_names=JOINTS)
    set_time(msg.header.stamp, start)
    for t in times:
        p, v, a = track.at(t + offset_s)
        pt = JointTrajectoryPoint(positions=p, velocities=v,
                                  accelerations=a if accelerations else [])
        set_time(pt.time_from_start, t - start)
        msg.points.append(pt)
    return msg


class Mount:
    """The client's view of the mount: status per axis, the plans, graph time."""

    def __init__(self, node):
        self.node, self.status, self.plans = node, {}, []
        self.enabled = False                   # the night's enable took effect
        self.aborted = False
        self.heard = time.monotonic()          # the newest /mount/status
        node.create_subscription(DiagnosticArray, '/mount/status', self._on_status, LATCHED)
        node.create_subscription(JointTrajectory, '/mount/plan', self._on_plan, LATCHED)
        self.clock = GraphTime(node)
        self.slew = node.create_publisher(JointTrajectory, '/mount/slew', STREAM)
        self.stream = node.create_publisher(JointTrajectory, '/mount/trajectory', STREAM)

    def _on_status(self, msg):
        self.heard = time.monotonic()
        for st in msg.status:
            self.status[st.hardware_id] = {kv.key: kv.value for kv in st.values}

    def _on_plan(self, msg):
        seq, arrive, *client = msg.header.frame_id.split(' ', 2) + ['']
        start = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.plans.append((int(seq), start, start + int(arrive) * 1e-9, client[0]))

    def call(self, name, kind=Trigger, **request):
        client = self.node.create_client(kind, name)
        if not client.wait_for_service(timeout_sec=20.0):
            raise SystemExit(f'{name}: no plant with operations on')
        future = client.call_async(kind.Request(**request))
        rclpy.spin_until_future_complete(self.node, future, timeout_sec=20.0)
        r = future.result()
        print(f'{name}: {"accepted" if r.success else "REFUSED"} - {r.message}', flush=True)
        return r.success

    def wait(self, predicate, timeout_s, every=None):
        """Spin until predicate() (wall time timeout); ``every()`` called each round.
        Raises Aborted when an axis leaves operation enabled or the plant is silent."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            rclpy.spin_once(self.node, timeout_sec=SPIN_S)
            if every is not None:
                every()
            self.check()
        return predicate()

    def check(self):
        """The night goes on only while every axis is enabled and the plant talks."""
        if time.monotonic() - self.heard > SILENT_S:
            raise Aborted(f'no /mount/status for {SILENT_S:g} s: the graph ended?')
        for j in JOINTS:
            st = self.status.get(j, {})
            if self.enabled and st.get('state') != 'operation_enabled':
                raise Aborted(f"{j}: {st.get('state')} ({st.get('last_fault') or 'no fault'})")

    def axes(self, key, value):
        return all(self.status.get(j, {}).get(key) == value for j in JOINTS)


class Streamer:
    """Single (time, position, velocity) points ``ahead`` of graph time at ``rate``."""

    def __init__(self, mount, args, track):
        self.mount, self.args, self.track = mount, args, track
        self.rng = random.Random(args.seed)
        self.t_next, self.sent = None, 0

    def __call__(self):
        now = self.mount.clock.now()
        if now is None or (self.t_next is not None and now < self.t_next):
            return
        self.t_next = now + 1.0 / self.args.rate + self.rng.uniform(-self.args.jitter,
                                                                   self.args.jitter)
        if self.rng.random() < self.args.drop:
            return
        t = now + self.args.ahead
        self.mount.stream.publish(trajectory(t, [t], self.track, self.args.clock_offset))
        self.sent += 1


def observe(mount, args, plan, visit):
    """One field: slew, stream, in position, expose. Its row (graph times) or None."""
    now = mount.clock.now()
    span = abs(visit.slew_s) * 2 + visit.field.exposure_s + MARGIN_S
    track = FieldTrack(plan, visit, now, now + span)
    seen = len(mount.plans)
    knots = [now + i * KNOT_S for i in range(int(span / KNOT_S) + 1)]
    mount.slew.publish(trajectory(now, knots, track, args.clock_offset, accelerations=True))
    if not mount.wait(lambda: len(mount.plans) > seen and mount.plans[-1][3] != '', 30.0):
        print(f'{visit.field.name}: the slew was not planned: {mount.status}', flush=True)
        return None
    _, start, arrive, _ = mount.plans[-1]
    stream = Streamer(mount, args, track)
    mount.wait(lambda: (mount.clock.now() or 0.0) >= arrive - args.ahead, 600.0)
    inpos = mount.wait(lambda: (mount.clock.now() or 0.0) > arrive and
                       mount.axes('in_position', 'true'), 120.0, stream)
    t_in = mount.clock.now()
    mount.wait(lambda: (mount.clock.now() or 0.0) >= t_in + visit.field.exposure_s, 600.0,
               stream)
    return dict(field=visit.field.name, slew_start=start, arrive=arrive, in_position=t_in,
                exposed=inpos, end=mount.clock.now(), points=stream.sent)


def night_plan(args):
    plan = load_plan(args.plan)
    fields = plan.fields[:args.fields] if args.fields else plan.fields
    if args.exposure_s:
        fields = tuple(dataclasses.replace(f, exposure_s=args.exposure_s) for f in fields)
    plan = dataclasses.replace(plan, fields=fields)
    v, a = math.radians(args.v_max), math.radians(args.a_max)
    return plan, schedule(plan, {'azimuth': (v, a), 'altitude': (v, a)})


def run(node, args):
    plan, visits = night_plan(args)
    epoch = epoch_of(node)
    if epoch[:19] != plan.start_utc[:19]:
        print(f'tcs_night: the graph time 0 is {epoch}, the plan starts {plan.start_utc}: '
              'the fields are computed for the plan', file=sys.stderr)
    mount = Mount(node)
    wait_for_reader(node, mount.slew)
    wait_for_reader(node, mount.stream)
    mount.wait(lambda: mount.clock.now() is not None and len(mount.status) == 2, 60.0)
    if not mount.call('/mount/take_control') or not mount.call('/mount/enable', SetBool,
                                                               data=True):
        return [], False
    mount.wait(lambda: mount.axes('brake', 'released') and
               mount.axes('state', 'operation_enabled'), 30.0)
    mount.enabled, rows = True, []
    try:
        for visit in visits:
            if visit.refused:
                print(f'{visit.field.name}: skipped - {visit.refused}', flush=True)
                continue
            row = observe(mount, args, plan, visit)
            if row is not None:
                rows.append(row)
                print(f"{row['field']}: slew {row['arrive'] - row['slew_start']:.2f} s, in "
                      f"position at {row['in_position']:.2f} s, exposed until "
                      f"{row['end']:.2f} s ({row['points']} points streamed)", flush=True)
    except Aborted as exc:
        print(f'tcs_night: the night is aborted: {exc}', flush=True)
        mount.enabled, mount.aborted = False, True
        if time.monotonic() - mount.heard > SILENT_S:
            return rows, False
    mount.enabled = False
    mount.call('/mount/stop')
    mount.wait(lambda: mount.axes('brake', 'engaged'), 60.0)
    mount.call('/mount/enable', SetBool, data=False)
    mount.call('/mount/release_control')
    return rows, not mount.aborted


def build_parser():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('plan', help='the night plan (config/nights/*.yaml)')
    ap.add_argument('--fields', type=int, help="only the plan's first N fields")
    ap.add_argument('--exposure-s', type=float, help="every exposure [s] (the plan's if not)")
    ap.add_argument('--rate', type=float, default=20.0, help='stream points per second')
    ap.add_argument('--ahead', type=float, default=0.3, help='send-ahead [s]')
    ap.add_argument('--jitter', type=float, default=0.0, help='+- this [s] on each period')
    ap.add_argument('--drop', type=float, default=0.0, help='share of points lost')
    ap.add_argument('--clock-offset', type=float, default=0.0,
                    help="this client's clock minus the graph's [s]")
    ap.add_argument('--v-max', type=float, default=0.97, help='slew speed for the schedule '
                    '[deg/s]')
    ap.add_argument('--a-max', type=float, default=1.9, help='slew acceleration for the '
                    'schedule [deg/s^2]')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--print-launch', action='store_true',
                    help="print the launcher's --set options for this night (graph time 0 at "
                         "the plan's start, the axes' zeros at its park position), exit")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.print_launch:
        plan, _ = night_plan(args)
        print(f'--set star_start_utc={plan.start_utc} --set azimuth_start_deg='
              f'{plan.park_deg[0]:g} --set altitude_start_deg={plan.park_deg[1]:g}')
        return 0
    rclpy.init()
    node = rclpy.create_node('tcs_night')
    try:
        rows, ok = run(node, args)
        print(f'tcs_night: {len(rows)} fields observed')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0 if rows and ok else 1


if __name__ == '__main__':
    sys.exit(main())

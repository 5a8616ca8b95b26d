"""A telescope control system's tracking stream (docs/trajectory.md): the axes' targets
of a star, computed with astropy on the client's own clock, sent on /mount/trajectory
as (time, position, velocity) points of both axes, ``--rate`` per second, each
``--ahead`` seconds ahead of the graph time; ``--jitter``, ``--drop`` and
``--clock-offset`` emulate a network and a badly synchronised host; ``--stop-after``
stops the stream (the axes extrapolate, then stop), ``--resume-after`` sends again;
``--table N`` sends one program-track table of N points instead of a stream.

Plain rclpy and the documented topics only: /mount/epoch (the UTC of graph time 0),
/mount/time_reference (realtime: the graph time's wall clock) or /clock (lockstep).
Start it beside a graph whose controller follows the trajectory and whose axes start
on the star, e.g. (the zeros are what it prints with --print-zeros)::

    python examples/tcs_stream.py --print-zeros --star Capella
    lamost-mount-launch --mode realtime --set reference=trajectory \\
        --set axes=azimuth,altitude --set azimuth_start_deg=AZ0 \\
        --set altitude_start_deg=ALT0 --set duration_s=60 &
    python examples/tcs_stream.py --star Capella --duration 60 --jitter 0.01 --drop 0.05
"""
import argparse
import math
import random
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import TimeReference
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from lamost_mount.core.sky.astrometry import altaz
from lamost_mount.core.sky.catalogue import SITES, parse_target

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
STREAM = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
CLOCK = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
#: the star's track is computed at this step [s] and interpolated between (linear:
#: 0.0003" at sidereal rates)
STEP_S = 0.1
#: the client ends when the graph's time has not moved for this long [s]: before it
#: first ran (the graph starting), and once it ran (the graph ended)
STALLED_S, ENDED_S = 60.0, 3.0
#: the client's spin period [s]: a 20 Hz stream needs no finer, and a client that wakes
#: more often takes CPU from the graph it streams to (on a two-core host)
SPIN_S = 0.01
#: before the graph's time runs the opening points are sent again this often [s] (the
#: launcher's start gate waits for them; one may have gone to a graph that was ending)
RESEND_S = 0.5


class StarTrack:
    """The star's absolute azimuth (continuous) and altitude [rad] from graph time 0."""

    def __init__(self, star, epoch_iso, duration_s, site='xinglong'):
        _, ra, dec = parse_target(star)
        self.t = np.arange(-2.0, duration_s + 4.0, STEP_S)
        az, alt = altaz(epoch_iso, self.t, ra, dec, SITES[site])
        self.az, self.alt = np.unwrap(np.asarray(az)), np.asarray(alt)

    def at(self, t):
        """((az, alt) [rad], (az', alt') [rad/s]) at graph time t [s]."""
        pos = [float(np.interp(t, self.t, x)) for x in (self.az, self.alt)]
        h = STEP_S
        vel = [(float(np.interp(t + h, self.t, x)) - float(np.interp(t - h, self.t, x)))
               / (2 * h) for x in (self.az, self.alt)]
        return pos, vel


class GraphTime:
    """The graph's time as this client sees it: /clock (lockstep), or the wall clock
    through /mount/time_reference (realtime)."""

    def __init__(self, node):
        self.clock, self.ref = None, None
        node.create_subscription(Clock, '/clock', self._on_clock, CLOCK)
        node.create_subscription(TimeReference, '/mount/time_reference', self._on_ref, LATCHED)

    def _on_clock(self, msg):
        self.clock = msg.clock.sec + msg.clock.nanosec * 1e-9

    def _on_ref(self, msg):
        self.ref = (msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9,
                    msg.time_ref.sec + msg.time_ref.nanosec * 1e-9)

    def now(self):
        if self.ref is not None:
            stamp, wall = self.ref
            return stamp + (time.time() - wall)
        return self.clock


def epoch_of(node, timeout_s=30.0):
    """The UTC instant of graph time 0 (ISO), from /mount/epoch."""
    got = []
    node.create_subscription(TimeReference, '/mount/epoch',
                             lambda m: got.append(m.time_ref), LATCHED)
    end = time.monotonic() + timeout_s
    while not got and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    if not got:
        raise SystemExit('no /mount/epoch: is the graph running?')
    t = got[0].sec + got[0].nanosec * 1e-9
    return time.strftime('%Y-%m-%dT%H:%M:%S', time.gmtime(t)) + f'{t % 1:.6f}'[1:]


def trajectory(start, times, track, offset_s=0.0):
    """The points of the graph times ``times`` [s], from ``start`` [s]; the star's
    position computed for the client's own clock, ``offset_s`` off the graph's."""
    msg = JointTrajectory(joint_names=['azimuth', 'altitude'])
    sec = int(math.floor(start))
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, int(round((start - sec) * 1e9))
    for t in times:
        pos, vel = track.at(t + offset_s)
        pt = JointTrajectoryPoint(positions=pos, velocities=vel)
        dt = t - start
        pt.time_from_start.sec = int(math.floor(dt))
        pt.time_from_start.nanosec = int(round((dt - math.floor(dt)) * 1e9))
        msg.points.append(pt)
    return msg


def wait_for_reader(node, pub, timeout_s=30.0):
    """Until the controller's subscription is matched (a first message is not lost)."""
    end = time.monotonic() + timeout_s
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)


def stream(node, args, track, clock):
    """Send the points; returns how many were sent and dropped."""
    pub = node.create_publisher(JointTrajectory, '/mount/trajectory', STREAM)
    rng = random.Random(args.seed)
    sent = dropped = 0
    period = 1.0 / args.rate
    # before the graph's time runs (the launcher's start gate waits for it): the
    # points of the first send-ahead
    first = [period * (i + 1) for i in range(max(1, int(args.ahead / period)))]
    wait_for_reader(node, pub)
    opening = [trajectory(first[0], first, track, args.clock_offset)]
    if args.table:                            # one table, then nothing more
        table = [first[-1] + period * (i + 1) for i in range(args.table)]
        opening.append(trajectory(table[0], table, track, args.clock_offset))
    resent = -math.inf
    t_next = None
    seen = (None, time.monotonic())           # the graph's time, when it last moved
    while rclpy.ok():
        rclpy.spin_once(node, timeout_sec=SPIN_S)
        now = clock.now()
        if now != seen[0]:
            seen = (now, time.monotonic())
        elif time.monotonic() - seen[1] > (STALLED_S if now is None else ENDED_S):
            break                             # the graph ended (or never started)
        if now is None:                       # until the graph's time runs: the opening
            if time.monotonic() - resent > RESEND_S:
                for msg in opening:
                    pub.publish(msg)
                resent = time.monotonic()
            continue
        if args.table:
            return len(first) + args.table, 0
        if now > args.duration:
            break
        if t_next is None:
            t_next = now
        if now < t_next:
            continue
        t_next += period + rng.uniform(-args.jitter, args.jitter)
        quiet = args.stop_after is not None and args.stop_after <= now and (
            args.resume_after is None or now < args.resume_after)
        if quiet:
            continue
        if rng.random() < args.drop:
            dropped += 1
            continue
        t = now + args.ahead
        pub.publish(trajectory(t, [t], track, args.clock_offset))
        sent += 1
    return sent, dropped


def build_parser():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--star', default='Capella')
    ap.add_argument('--duration', type=float, default=60.0, help='graph time [s] to stream')
    ap.add_argument('--rate', type=float, default=20.0, help='points per second')
    ap.add_argument('--ahead', type=float, default=0.3, help='send-ahead [s]')
    ap.add_argument('--jitter', type=float, default=0.0, help='+- this [s] on each period')
    ap.add_argument('--drop', type=float, default=0.0, help='share of points lost')
    ap.add_argument('--clock-offset', type=float, default=0.0,
                    help="this client's clock minus the graph's [s]: it computes the star "
                         'for its own time and stamps the points with the graph time')
    ap.add_argument('--stop-after', type=float, default=None, help='stop sending at [s]')
    ap.add_argument('--resume-after', type=float, default=None, help='send again at [s]')
    ap.add_argument('--table', type=int, default=0, metavar='N',
                    help='send one table of N points (at --rate) instead of a stream')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--epoch', default=None, help='UTC of graph time 0 (default: /mount/epoch)')
    ap.add_argument('--print-zeros', action='store_true',
                    help="print the star's azimuth and altitude [deg] at graph time 0, exit")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.print_zeros:
        track = StarTrack(args.star, args.epoch or '2026-12-16T13:00:00', 1.0)
        (az, alt), _ = track.at(0.0)
        print(f'azimuth_start_deg={math.degrees(az):.9f} altitude_start_deg='
              f'{math.degrees(alt):.9f}')
        return 0
    rclpy.init()
    node = rclpy.create_node('tcs_stream')
    try:
        epoch = args.epoch or epoch_of(node)
        span = args.duration + args.ahead + (args.table + 10) / args.rate
        track = StarTrack(args.star, epoch, span)
        sent, dropped = stream(node, args, track, GraphTime(node))
        print(f'tcs_stream: {sent} points sent, {dropped} dropped (epoch {epoch})')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

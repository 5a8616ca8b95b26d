#!/usr/bin/env python3
"""A user's own controller for the emulated mount, written against the topics alone.

It uses nothing of lamost_mount: it subscribes to the observer's estimate
(/mount/observer/state, trajectory_msgs/JointTrajectory: one point with, per joint
'azimuth' and, in a two-axis run, 'altitude', position [rad], velocity [rad/s],
acceleration [rad/s^2]) and answers each estimate with the drive voltages on
/mount/drive_voltage (geometry_msgs/Vector3Stamped, vector.x azimuth, vector.y
altitude [V]) stamped with the estimate's own stamp - the sample time the command
acts from. The law, per joint: a PID on the position error with velocity
feed-forward, saturated at the drive limit; the reference is the paper's sine,
10" sin t + 10", computed from the stamp.

    python examples/pid_controller.py --ros-args -p kp:=5.3e6 -p ki:=8.4e7 -p kd:=1e5

Replace the emulator's controller with it:

    lamost-mount-launch --mode realtime --external controller="python examples/pid_controller.py"

The launcher's own nodes run with SCHED_FIFO in realtime where it is permitted;
give yours the same with ``chrt`` (util-linux), or it loses every wake-up to them:

    lamost-mount-launch --mode realtime --external controller="chrt -f 10 python ..."

Executor (parameter ``executor``): 'events' (default), rclpy's EventsExecutor, which
costs ~0.2 ms per message where the SingleThreadedExecutor ('single') costs
0.25-1.1 ms - what decides whether a Python node keeps up at 1 kHz. The
EventsExecutor of rclpy 7.1.5 must only ever be spun with a timeout (without one
it spins at 100 % CPU and ignores shutdown; fixed upstream in 7.1.8): this loop
always passes one.
"""
import math
import signal
import sys

import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

ARCSEC = math.pi / 648000.0
EXECUTORS = ('events', 'single')
COMPONENT = {'azimuth': 'x', 'altitude': 'y'}     # each axis's voltage in the command
QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                 reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


class PidController(Node):
    """PID with velocity feed-forward on the observer's estimate, one per joint."""

    def __init__(self):
        super().__init__('pid_controller')
        p = {name: self.declare_parameter(name, value).value for name, value in (
            ('kp', 5.3e6), ('ki', 8.4e7), ('kd', 1.0e5), ('feedforward', 1000.0),
            ('voltage_limit', 48.0), ('rate_hz', 1000.0), ('executor', 'events'))}
        if p['executor'] not in EXECUTORS:
            raise ValueError(f"parameter 'executor': one of {', '.join(EXECUTORS)}, "
                             f"got {p['executor']!r}")
        self.executor_kind = p['executor']
        self.kp, self.ki, self.kd = p['kp'], p['ki'], p['kd']
        self.kff, self.limit, self.ts = p['feedforward'], p['voltage_limit'], 1.0 / p['rate_hz']
        self.integral = dict.fromkeys(COMPONENT, 0.0)
        self.last = None                                  # the last stamp answered
        self.pub = self.create_publisher(Vector3Stamped, '/mount/drive_voltage', QOS)
        self.create_subscription(JointTrajectory, '/mount/observer/state', self.on_state, QOS)
        self.cmd = Vector3Stamped()

    @staticmethod
    def reference(t):
        """The paper's sine: k(t) [rad] and k'(t) [rad/s]."""
        return (10.0 * math.sin(t) + 10.0) * ARCSEC, 10.0 * math.cos(t) * ARCSEC

    def on_state(self, msg):
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        joints = [j for j in msg.joint_names if j in COMPONENT]
        if not msg.points or not joints or stamp == self.last:
            return
        pt = msg.points[0]
        names = list(msg.joint_names)
        states = {j: (pt.positions[names.index(j)], pt.velocities[names.index(j)])
                  for j in joints}
        if not all(math.isfinite(x) for pv in states.values() for x in pv):
            return
        k, k1 = self.reference(stamp[0] + stamp[1] * 1e-9)
        self.cmd.vector.x = self.cmd.vector.y = self.cmd.vector.z = 0.0
        for joint, (pos, vel) in states.items():
            setattr(self.cmd.vector, COMPONENT[joint], self.law(joint, k - pos, k1 - vel, k1))
        self.last = stamp
        self.cmd.header.stamp = msg.header.stamp
        self.cmd.header.frame_id = joints[0] if len(joints) == 1 else 'mount'
        self.pub.publish(self.cmd)

    def law(self, joint, e, ed, k1):
        """The saturated PID + feed-forward of one joint [V]."""
        u_raw = self.kp * e + self.ki * (self.integral[joint] + self.ts * e) + \
            self.kd * ed + self.kff * k1
        u = max(-self.limit, min(self.limit, u_raw))
        if u == u_raw or e * u_raw < 0:                  # anti-windup: conditional
            self.integral[joint] += self.ts * e
        return u


def make_executor(kind):
    """The executor named by the parameter ``executor``."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def main():
    rclpy.init()
    try:
        node = PidController()
    except ValueError as exc:
        print(f'pid_controller: refused: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = make_executor(node.executor_kind)
    executor.add_node(node)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)     # always with a timeout (see above)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

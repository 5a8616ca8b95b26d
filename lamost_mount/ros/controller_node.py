"""Controller node: the control path (core/loop/control.py) - reference + HOSM law.

For each observer estimate (/mount/observer/state) it publishes the drive voltage
on /mount/drive_voltage stamped with the sample it acts from, and the reference
on /mount/reference. It also reads the encoder: while the observer's estimate is
stale it answers each encoder sample with the degraded law and reports DEGRADED
on /diagnostics (docs/robustness.md). ``hosm_true_accel`` also reads /mount/truth.

Run: ``ros2 run lamost_mount controller --ros-args --params-file config/default.yaml``
"""
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..core.config import CONTROLLER
from ..core.loop.control import ControlPath
from .diagnostics import HopLatency, RateMeter, publish_status
from .messages import (JOINT, TOPICS, SampleClock, joint_sample, set_point, trajectory_msg,
                       trajectory_sample)
from .params import ParamBinding
from .qos import DIAG_QOS, PUB_QOS, sub_qos
from .runtime import run_node

RUNTIME = ('baseline_tuning', 'hosm_gain', 'hosm_beta1', 'hosm_beta2', 'hosm_law', 'reference',
           'sine_amplitude_arcsec', 'sine_offset_arcsec', 'sine_omega',
           'slope_rate_arcsec_s', 'slope_offset_arcsec', 'tracking_rate_arcsec_s',
           'tracking_offset_arcsec')


class ControllerNode(Node):
    """HOSM position controller of the azimuth axis."""

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self.params = ParamBinding(self, CONTROLLER, runtime=RUNTIME,
                                   on_change=self._on_params)
        sc = self.sc = self.params.scenario
        self.sclock = SampleClock(sc.rate_hz)
        self.path = ControlPath(sc)
        self.first_sample = None             # first sample this process published
        self.rate_meter = RateMeter()
        self.hop = HopLatency()              # /mount/observer/state publish -> take
        self.pub_cmd = self.create_publisher(Vector3Stamped, TOPICS['drive_voltage'],
                                             PUB_QOS)
        self.pub_ref = self.create_publisher(JointTrajectory, TOPICS['reference'], PUB_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        qos = sub_qos(sc)
        self.create_subscription(JointTrajectory, TOPICS['observer_state'], self._on_state,
                                 qos)
        self.create_subscription(JointState, TOPICS['encoder'], self._on_encoder, qos)
        if self.path.source == 'truth':
            self.create_subscription(JointTrajectory, TOPICS['truth'], self._on_truth, qos)
        self._m_cmd, self._m_ref = Vector3Stamped(), trajectory_msg()
        self._m_cmd.header.frame_id = JOINT
        self._degraded = False
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_params(self, sc, changes):
        self.path.retune(sc)
        self.sc = sc
        self.get_logger().info(f'applied at runtime: {changes}')

    # ------------------------------------------------------------------ inputs
    def _on_state(self, msg, info):
        self.hop.add(info)
        sample = trajectory_sample(msg)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        age = self.sclock.samples(msg.points[0].time_from_start)
        self._publish(self.path.estimate(self.sclock.index(msg.header.stamp), *sample[:3],
                                         age=age, now=time.monotonic()))

    def _on_encoder(self, msg):
        sample = joint_sample(msg)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        self._publish(self.path.encoder(self.sclock.index(msg.header.stamp), *sample,
                                        now=time.monotonic()))

    def _on_truth(self, msg):
        sample = trajectory_sample(msg)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        self._publish(self.path.truth(self.sclock.index(msg.header.stamp), sample[2]))

    # ------------------------------------------------------------------ outputs
    def _publish(self, commands):
        self._log_watch()
        for idx, u, ref, _ in commands:
            if self.first_sample is None:
                self.first_sample = idx      # this process's first (the launcher's outage)
            m = self._m_cmd
            self.sclock.to_msg(idx, m.header.stamp)
            m.vector.x = u
            self.pub_cmd.publish(m)
            r = self._m_ref
            self.sclock.to_msg(idx, r.header.stamp)
            set_point(r, ref[0], ref[1], ref[2])
            self.pub_ref.publish(r)

    def _log_watch(self):
        degraded = self.path.watch.degraded
        if degraded != self._degraded:
            self._degraded = degraded
            w = self.path.watch
            if degraded:
                self.get_logger().warn(f'observer estimate stale at sample {w.entry_k}: '
                                       f'degraded law {self.sc.degraded_law!r}')
            else:
                self.get_logger().info('observer estimates fresh again at sample '
                                       f"{self.path.stats['recovered_at_sample']}: nominal law")

    def _publish_diagnostics(self):
        p, w = self.path, self.path.watch
        values = dict(p.stats, loop_rate_hz=self.rate_meter.rate(p.stats['commands']),
                      last_sample=-1 if p.last_idx is None else p.last_idx,
                      first_sample=-1 if self.first_sample is None else self.first_sample,
                      estimated_tracking_error_rms_arcsec=p.tracking_error_rms_arcsec(),
                      reference=self.sc.reference, hosm_law=self.sc.hosm_law,
                      hosm_gain=self.sc.hosm_gain, degraded=w.degraded,
                      degraded_entries=w.entries, degraded_exits=w.exits,
                      degraded_from_sample=-1 if w.entry_k is None else w.entry_k,
                      degraded_law=self.sc.degraded_law, **self.hop.summary('hop_state'))
        level = DiagnosticStatus.OK
        msg = 'tracking' if p.last_idx is not None else 'waiting for the observer'
        if w.degraded:
            level = DiagnosticStatus.WARN
            msg = f'DEGRADED: observer estimate stale, {self.sc.degraded_law} law on the encoder'
        if p.stats['rejected_invalid']:
            level = DiagnosticStatus.WARN
            msg += '; invalid estimates refused'
        publish_status(self.pub_diag, 'lamost_mount/controller', level, msg, values,
                       self.sclock.to_msg(max(p.last_idx or 0, 0), Time()))

    def close(self):
        pass


def main(args=None):
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

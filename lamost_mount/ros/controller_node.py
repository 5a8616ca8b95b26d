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
from .diagnostics import HopLatency, RateMeter, Trace, publish_status
from . import wire
from .messages import TOPICS, SampleClock
from .params import ParamBinding
from .qos import DIAG_QOS, PUB_QOS, sub_qos
from .runtime import run_node, take_all

WATCH_S = 0.05       # the encoder is taken at least this often without estimates
RUNTIME = ('baseline_tuning', 'hosm_gain', 'hosm_beta1', 'hosm_beta2', 'hosm_law', 'reference',
           'sine_amplitude_arcsec', 'sine_offset_arcsec', 'sine_omega',
           'slope_rate_arcsec_s', 'slope_offset_arcsec', 'tracking_rate_arcsec_s',
           'tracking_offset_arcsec')


class ControllerNode(Node):
    """HOSM position controller of the azimuth axis."""

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self.params = ParamBinding(self, CONTROLLER, runtime=RUNTIME,
                                   on_change=self._on_params, refuse=self._refuse)
        sc = self.sc = self.params.scenario
        self.sclock = SampleClock(sc.rate_hz)
        self.path = ControlPath(sc)
        self.first_sample = None             # first sample this process published
        self.rate_meter = RateMeter()
        self.hop = HopLatency()              # /mount/observer/state publish -> take
        self.trace = Trace('controller')
        self.pub_cmd = self.create_publisher(Vector3Stamped, TOPICS['drive_voltage'],
                                             PUB_QOS)
        self.pub_ref = self.create_publisher(JointTrajectory, TOPICS['reference'], PUB_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        qos = sub_qos(sc)
        self.create_subscription(JointTrajectory, TOPICS['observer_state'], self._on_state,
                                 qos, raw=True)
        self.encoder = self.create_subscription(JointState, TOPICS['encoder'],
                                                self._on_encoder, qos, raw=True)
        # the encoder triggers a command only for the Levant state source and waits
        # with the measured position; otherwise it serves the watch and the degraded
        # law, and is taken before each estimate and at least every WATCH_S: it never
        # wakes the process on its own
        passive = self.path.source != 'levant' and not self.path.measured
        self.passive_subscriptions = {self.encoder} if passive else set()
        self.watch_ns = int(min(WATCH_S, sc.observer_timeout_periods * sc.ts / 2) * 1e9)
        self.last_take_ns = time.monotonic_ns()
        if self.path.source == 'truth':
            self.create_subscription(JointTrajectory, TOPICS['truth'], self._on_truth, qos,
                                     raw=True)
        self._degraded = False
        self.later = []                      # work behind the critical output (runtime)
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _refuse(self, sc, changes):
        """A star track is computed at start-up (astropy: about a second): a
        switch to it while running would stall the loop."""
        if 'reference' in changes and sc.reference == 'star' != self.sc.reference:
            return ("parameter 'reference': 'star' is set at start-up only (its track is "
                    'computed when the node starts); restart the node to change it')
        return None

    def _on_params(self, sc, changes):
        self.path.retune(sc)
        self.sc = sc
        self.get_logger().info(f'applied at runtime: {changes}')

    # ------------------------------------------------------------------ inputs
    def _take_encoder(self):
        self.last_take_ns = time.monotonic_ns()
        if self.passive_subscriptions:
            take_all(self.encoder, 1000)

    def deadline_ns(self):
        """No estimate for watch_ns: take the encoder (the watch may call the observer
        stale and the degraded law answer)."""
        return self.last_take_ns + self.watch_ns if self.passive_subscriptions else None

    def on_deadline(self):
        self._take_encoder()

    def _on_state(self, data, info):
        self._take_encoder()
        self.hop.add(info)
        sample = wire.point(data)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        ns, pos, vel, acc, _, age_ns = sample
        self.trace('state_taken', self.sclock.index_ns(ns))
        self._publish(self.path.estimate(self.sclock.index_ns(ns), pos, vel, acc,
                                         age=self.sclock.index_ns(age_ns),
                                         now=time.monotonic()))

    def _on_encoder(self, data):
        sample = wire.joint(data)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        self._publish(self.path.encoder(self.sclock.index_ns(sample[0]), *sample[1:],
                                        now=time.monotonic()))

    def _on_truth(self, data):
        sample = wire.point(data)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        self._publish(self.path.truth(self.sclock.index_ns(sample[0]), sample[3]))

    # ------------------------------------------------------------------ outputs
    def _publish(self, commands):
        self._log_watch()
        for idx, u, ref, _ in commands:
            if self.first_sample is None:
                self.first_sample = idx      # this process's first (the launcher's outage)
            ns = self.sclock.stamp_ns(idx)
            self.pub_cmd.publish(wire.VECTOR3.pack(ns, x=u))       # first: the plant waits
            self.trace('command_out', idx)
            self.later.append(lambda ns=ns, ref=ref: self.pub_ref.publish(wire.REFERENCE.pack(
                ns, position=ref[0], velocity=ref[1], acceleration=ref[2])))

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
        self.trace.write()


def main(args=None):
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

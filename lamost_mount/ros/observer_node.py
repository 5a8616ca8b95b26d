"""Observer node: the estimation path (core/loop/estimation.py) on the encoder stream.

Subscribes to /mount/encoder and the voltages the drive applies; publishes each
estimate on /mount/observer/state (position, velocity, acceleration, disturbance
and the estimate's age in one JointTrajectory: what the controller needs, one
message per hop), then the acceleration and disturbance again as AccelStamped /
WrenchStamped for plotting tools.

Voltages: in lockstep without command faults or a slew-rate limit the voltage
over [t_j, t_j+1) is clamp(command of sample j - command_delay_steps), taken
from the command itself (which reaches the plant and this node at once: the
plant's applied-voltage message stays off the loop's critical path and is
checked against it); otherwise the plant's /mount/applied_voltage.

A restarted observer in lockstep joins the running loop deliberately
(:meth:`ObserverNode._joining`) and starts at the newest sample.

Run: ``ros2 run lamost_mount observer --ros-args --params-file config/default.yaml``
"""
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..core.config import OBSERVER
from ..core.loop.estimation import EstimationPath
from ..core.loop.inputs import finite
from .diagnostics import HopLatency, RateMeter, publish_status
from .messages import JOINT, TOPICS, SampleClock, joint_sample, set_point, trajectory_msg
from .params import ParamBinding
from .qos import DIAG_QOS, PUB_QOS, sub_qos
from .runtime import run_node

RUNTIME = ('adaptation_rate', 'adaptation_regularisation', 'leakage', 'theta_bound')
JOIN_SETTLE_S = 1.0  # lockstep restart: the graph must hold this long before the start


class ObserverNode(Node):
    """Adaptive observer of acceleration and disturbance."""

    def __init__(self, **kwargs):
        super().__init__('observer', **kwargs)
        self.params = ParamBinding(self, OBSERVER, runtime=RUNTIME,
                                   on_change=lambda sc, _: self.path.retune(sc))
        sc = self.sc = self.params.scenario
        self.sclock = SampleClock(sc.rate_hz)
        self.path = EstimationPath(sc)
        self.realtime = sc.mode == 'realtime'
        self.joined = self.realtime          # lockstep: see _joining
        self._join_mark = None
        self.first_sample = None             # first sample this process published
        self._resyncs = 0
        self.rate_meter = RateMeter()
        self.hop = HopLatency()              # /mount/encoder publish -> take
        self.pub_state = self.create_publisher(JointTrajectory, TOPICS['observer_state'],
                                               PUB_QOS)
        self.pub_acc = self.create_publisher(AccelStamped, TOPICS['observer_acceleration'],
                                             PUB_QOS)
        self.pub_dist = self.create_publisher(WrenchStamped,
                                              TOPICS['observer_disturbance'], PUB_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        qos = sub_qos(sc)
        self.create_subscription(Vector3Stamped, TOPICS['applied_voltage'],
                                 self._on_applied, qos)
        command_faults = sc.command_drop_probability > 0 or sc.command_extra_delay_s > 0
        if not self.realtime and not command_faults and sc.voltage_rate_limit == 0:
            self.lead = 1 if sc.delay_compensation else 0
            for j in range(sc.command_delay_steps):
                self.path.voltage(j, 0.0, from_drive=False)
            self.create_subscription(Vector3Stamped, TOPICS['drive_voltage'],
                                     self._on_command, qos)
        self.create_subscription(JointState, TOPICS['encoder'], self._on_encoder, qos)
        self._m_state, self._m_acc, self._m_dist = (trajectory_msg(), AccelStamped(),
                                                    WrenchStamped())
        self._m_acc.header.frame_id = self._m_dist.header.frame_id = JOINT
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        if self.realtime and self.path.held.delay_ns > 0:
            self.create_timer(min(sc.ts, 0.001), lambda: self._publish(
                self.path.release_held()), clock=steady)

    # ------------------------------------------------------------------ inputs
    def _on_command(self, msg):
        """Lockstep: the voltage a command will be applied as (clamped as the drive
        clamps it; the drive refuses a non-finite one)."""
        u = msg.vector.x
        if not finite(u):
            return
        lim = self.sc.voltage_limit
        idx = self.sclock.index(msg.header.stamp) - self.lead + self.sc.command_delay_steps
        if not self.path.has_voltage(idx):
            self._publish(self.path.voltage(idx, max(-lim, min(lim, u)), from_drive=False))

    def _on_applied(self, msg):
        self._publish(self.path.voltage(self.sclock.index(msg.header.stamp), msg.vector.x))

    def _on_encoder(self, msg, info):
        self.hop.add(info)
        sample = joint_sample(msg)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        idx = self.sclock.index(msg.header.stamp)
        if not self.joined and self._joining(idx):
            return
        self._publish(self.path.encoder(idx, *sample))

    def _joining(self, idx):
        """Lockstep: True while this observer, started into a running loop (its first
        encoder sample is not the first of the run), waits for its graph - the
        readers of its estimates, the writers of encoder and voltages - to hold still
        for JOIN_SETTLE_S (discovery is two-sided: a controller that has not yet
        matched this writer would get the first estimates late, in a burst) and for
        the voltage its first step needs. It then starts at the newest sample, and
        the controller's degraded law waits for its estimates from there."""
        if self.path.last_idx is None and idx <= self.sc.command_delay_steps and \
                self._join_mark is None:
            self.joined = True               # the start of the run: the plant waited
            return False
        graph = (self.pub_state.get_subscription_count(),
                 self.count_publishers(TOPICS['encoder']),
                 self.count_publishers(TOPICS['applied_voltage']))
        now = time.monotonic()
        if self._join_mark is None or self._join_mark[0] != graph or graph[0] < 1:
            self._join_mark = (graph, now)
            return True
        if now - self._join_mark[1] < JOIN_SETTLE_S:
            return True
        if not self.path.has_voltage(idx if self.sc.delay_compensation else idx - 1):
            return True
        self.joined = True
        self.get_logger().info(f'joined the running loop at sample {idx}')
        return False

    # ------------------------------------------------------------------ outputs
    def _publish(self, outputs):
        """Each output: the state first (the controller waits for it), then the
        acceleration and the disturbance for tools."""
        if self.path.stats['resyncs'] != self._resyncs:
            self._resyncs = self.path.stats['resyncs']
            self.get_logger().warn('a voltage can no longer come: estimate restarted at '
                                   f'sample {self.path.last_idx}')
        sc = self.sclock
        for idx, est, age, _ in outputs:
            if self.first_sample is None:
                self.first_sample = idx      # this process's first (the launcher's outage)
            m = self._m_state
            sc.to_msg(idx, m.header.stamp)
            set_point(m, est.position, est.velocity, est.acceleration, est.disturbance)
            sc.duration_to_msg(age, m.points[0].time_from_start)
            self.pub_state.publish(m)
            a, d = self._m_acc, self._m_dist
            sc.to_msg(idx, a.header.stamp)
            a.accel.angular.z = est.acceleration
            self.pub_acc.publish(a)
            sc.to_msg(idx, d.header.stamp)
            d.wrench.torque.z = est.disturbance
            self.pub_dist.publish(d)

    def _publish_diagnostics(self):
        p = self.path
        values = dict(p.stats, injected_encoder_losses=p.link.dropped,
                      loop_rate_hz=self.rate_meter.rate(p.stats['samples']),
                      last_sample=-1 if p.last_idx is None else p.last_idx,
                      first_sample=-1 if self.first_sample is None else self.first_sample,
                      theta_hat=' '.join(f'{v:.6g}' for v in p.obs.theta),
                      **self.hop.summary('hop_encoder'))
        level = DiagnosticStatus.OK
        msg = 'estimating' if p.last_idx is not None else 'waiting for the encoder'
        if p.stats['rejected_invalid'] or p.stats['voltage_missing']:
            level = DiagnosticStatus.WARN
            msg += '; invalid or missing inputs'
        publish_status(self.pub_diag, 'lamost_mount/observer', level, msg, values,
                       self.sclock.to_msg(max(p.last_idx or 0, 0), Time()))

    def close(self):
        pass


def main(args=None):
    return run_node(ObserverNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

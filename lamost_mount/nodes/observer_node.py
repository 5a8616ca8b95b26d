"""Observer node: the adaptive observer (lamost_mount.observer) on the encoder stream.

Subscribes to /mount/encoder and /mount/applied_voltage (the voltage the drive
applied over [t_k, t_k+1)); for each encoder sample k it runs
``predict(u_k-1)`` then ``correct(y_k)`` - the offline simulator's order - and
publishes the filtered position, velocity, acceleration and disturbance
estimate stamped t_k: all four in one JointTrajectory on /mount/observer/state
(what the controller uses: one message per hop), then the acceleration and
the disturbance again as AccelStamped / WrenchStamped for plotting tools. With delay_compensation it publishes instead the
one-step prediction for t_k+1, stamped t_k+1.

lockstep: a sample waits until the applied voltage it needs has arrived, so
the result does not depend on message timing. realtime: it never waits; a
missing voltage is replaced by the last known one and counted.

Encoder samples are validated: NaN/Inf, a missing joint, a position beyond
encoder_position_limit_arcsec, a velocity or a jump from the last sample
faster than encoder_speed_limit_arcsec_s, and stale stamps are refused and
counted (/diagnostics), never integrated.

Injected faults on the encoder path (encoder_drop_probability,
encoder_extra_delay_s; link.py): in lockstep the same seeded link as the
offline simulator - a lost sample is a step without correction (coast), a
delayed one is corrected late and propagated to the present (forecast). In
realtime a lost message is dropped and a delayed one is held on the
monotonic clock.

Run: ``ros2 run lamost_mount observer --ros-args --params-file config/default.yaml``
"""

import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import AccelStamped, Vector3Stamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..link import HeldQueue, LossyLink, delay_steps
from ..observer import AdaptiveObserver
from ..scenario import OBSERVER
from ..units import arcsec_to_rad
from .common import (DIAG_QOS, JOINT, PUB_QOS, TOPICS, publish_status, finite, HopLatency,
                     joint_sample, ParamBinding, RateMeter, run_node, SampleClock, set_point, sub_qos,
                     trajectory_msg)

RUNTIME = ('adaptation_rate', 'adaptation_regularisation', 'leakage', 'theta_bound')
KEEP = 200          # applied voltages kept (samples)
JOIN_SETTLE_S = 1.0  # lockstep restart: the graph must hold this long before the start


class ObserverNode(Node):
    """Adaptive observer of acceleration and disturbance."""

    def __init__(self, **kwargs):
        kwargs.setdefault('parameter_overrides', [Parameter('use_sim_time', value=True)])
        super().__init__('observer', **kwargs)
        self.params = ParamBinding(self, OBSERVER, runtime=RUNTIME,
                                   on_change=self._on_params)
        sc = self.sc = self.params.scenario
        self.sclock = SampleClock(sc.rate_hz)
        self.obs = AdaptiveObserver.from_scenario(sc)
        self.realtime = sc.mode == 'realtime'
        self.applied = {}
        self.last_u = 0.0
        self.pending = {}                # encoder samples waiting for a voltage
        self.last_idx = None
        self.cache = None
        self.run_n = 0                   # estimates since this estimate (re)started
        self.joined = self.realtime      # lockstep: see _joining
        self._join_mark = None
        self.rate_meter = RateMeter()
        self.first_sample = None             # first sample this process published
        self.hop = HopLatency()              # /mount/encoder publish -> take
        self.stats = dict(samples=0, rejected_invalid=0, rejected_stale=0, duplicates=0,
                          voltage_missing=0, rejected_voltage=0, voltage_mismatch=0, gaps=0,
                          rejected_absurd=0, resyncs=0)
        self.pos_limit = arcsec_to_rad(sc.encoder_position_limit_arcsec)
        self.speed_limit = arcsec_to_rad(sc.encoder_speed_limit_arcsec_s)
        self.last_meas = None            # (index, position) of the last accepted sample
        # encoder path faults (link.py); lockstep: lagged observer, see _process_link
        self.link = LossyLink.from_scenario(sc, 'encoder')
        self.d_enc = delay_steps(sc.encoder_extra_delay_s, sc.rate_hz)
        self._held = HeldQueue(sc.encoder_extra_delay_s)    # realtime: (index, sample)
        self.link_k = None               # lockstep with a link: newest sample handled
        self.plant_max = None            # newest applied voltage from the plant itself
        self.pub_state = self.create_publisher(JointTrajectory, TOPICS['observer_state'],
                                               PUB_QOS)
        self.pub_acc = self.create_publisher(AccelStamped, TOPICS['observer_acceleration'],
                                             PUB_QOS)
        self.pub_dist = self.create_publisher(WrenchStamped,
                                              TOPICS['observer_disturbance'], PUB_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        self.create_subscription(Vector3Stamped, TOPICS['applied_voltage'],
                                 self._on_applied, sub_qos(self.sc))
        command_faults = sc.command_drop_probability > 0 or sc.command_extra_delay_s > 0
        # with a slew-rate limit the applied voltage is not clamp(command): the plant's word
        if not self.realtime and not command_faults and sc.voltage_rate_limit == 0:
            # lockstep: the voltage over [t_j, t_j+1) is clamp(command of sample
            # j - command_delay_steps); taking it from the command (which reaches
            # the plant and this node at once) keeps the plant's applied-voltage
            # message off the loop's critical path. The plant's message, when it
            # comes, must agree (counted as voltage_mismatch otherwise).
            self.lead = 1 if sc.delay_compensation else 0
            for j in range(sc.command_delay_steps):
                self.applied[j] = 0.0
            self.create_subscription(Vector3Stamped, TOPICS['drive_voltage'],
                                     self._on_command, sub_qos(self.sc))
        self.create_subscription(JointState, TOPICS['encoder'], self._on_encoder, sub_qos(self.sc))
        self._m_state = trajectory_msg()
        self._m_acc = AccelStamped()
        self._m_dist = WrenchStamped()
        for m in (self._m_acc, self._m_dist):
            m.header.frame_id = JOINT
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        if self.realtime and self._held.delay_ns > 0:
            self.create_timer(min(sc.ts, 0.001), self._release_held,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_params(self, sc, changes):
        o = self.obs
        o.mu = sc.adaptation_rate
        o.nu = sc.adaptation_regularisation
        o.leak = sc.leakage * sc.ts
        o.bound = sc.theta_bound
        self.sc = sc

    # ------------------------------------------------------------------ inputs
    def _on_command(self, msg):
        u = msg.vector.x
        if not finite(u):
            return                              # the plant refuses it too
        lim = self.sc.voltage_limit
        idx = self.sclock.index(msg.header.stamp) - self.lead + self.sc.command_delay_steps
        if idx not in self.applied:
            self._store_voltage(idx, max(-lim, min(lim, u)))

    def _on_applied(self, msg):
        u = msg.vector.x
        if not finite(u):
            self.stats['rejected_voltage'] += 1
            return
        idx = self.sclock.index(msg.header.stamp)
        if self.plant_max is None or idx > self.plant_max:
            self.plant_max = idx
        known = self.applied.get(idx)
        if known is not None:
            if known != u:
                self.stats['voltage_mismatch'] += 1
            return
        self._store_voltage(idx, u)

    def _store_voltage(self, idx, u):
        self.applied[idx] = u
        if len(self.applied) > KEEP + self.d_enc and self.last_idx is not None:
            # drop only what is behind the processed sample: a lagging observer in
            # lockstep must still find every voltage it has to wait for
            for key in [j for j in self.applied if j < self.last_idx - 1 - self.d_enc]:
                del self.applied[key]
        if self.pending:
            self._process()

    def _on_encoder(self, msg, info):
        self.hop.add(info)
        sample = joint_sample(msg)
        if sample is None:
            self.stats['rejected_invalid'] += 1
            return
        idx = self.sclock.index(msg.header.stamp)
        if self.last_idx is not None and idx <= self.last_idx:
            if idx == self.last_idx and self.cache is not None:
                self.stats['duplicates'] += 1      # plant re-sent: answer again
                self._publish(*self.cache)
            else:
                self.stats['rejected_stale'] += 1
            return
        if not self._plausible(idx, sample):
            self.stats['rejected_absurd'] += 1
            return
        self.last_meas = (idx, sample[0])
        if not self.realtime and self._joining(idx):
            return
        if self.link.active:
            if not self.realtime:
                self.pending[idx] = sample
                self._process_link()
                return
            if self.link.lost():
                return
            if self._held.delay_ns > 0:
                self._held.hold((idx, sample))
                return
        self.pending[idx] = sample
        self._process()

    def _joining(self, idx):
        """Lockstep: True while this observer, started into a running loop (a
        restart: its first encoder sample is not the first of the run), waits for
        its graph - the readers of its estimates, the writers of encoder and
        voltages - to hold still for JOIN_SETTLE_S of wall time (discovery is
        two-sided: a controller that has not yet matched this writer would get
        the first estimates late, in a burst, after the degraded law had run the
        plant on; seen ~1000 samples late; with 0.5 s still 180-270 samples in
        half the runs, none in 5 with 1 s) and for the voltage stream to be
        current (the voltage its next step needs has come; seen ~200 samples
        late with delay compensation). It then starts at the newest sample,
        and the controller's degraded law waits for its estimates from there
        (supervisor.ObserverWatch.wait_for_estimate)."""
        if self.joined:
            return False
        if self.last_idx is None and idx <= self.sc.command_delay_steps and \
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
        # and the voltages flow: the one the first step needs is already here
        # (else the first estimates wait for a late burst while the loop runs on)
        if (idx if self.sc.delay_compensation else idx - 1) not in self.applied:
            return True
        self.joined = True
        self.get_logger().info(f'joined the running loop at sample {idx}')
        return False

    def _plausible(self, idx, sample):
        """Magnitude checks: position range, speed, jump from the last sample."""
        pos, vel = sample
        if abs(pos) > self.pos_limit or abs(vel) > self.speed_limit:
            return False
        if self.last_meas is not None and idx > self.last_meas[0]:
            j, p = self.last_meas
            if abs(pos - p) > self.speed_limit * (idx - j) * self.sclock.ts:
                return False
        return True

    def _release_held(self):
        """Realtime: encoder samples held for the injected delay arrive now."""
        for idx, sample in self._held.due():
            if self.last_idx is None or idx > self.last_idx:
                self.pending[idx] = sample
        if self.pending:
            self._process()

    def _voltage(self, idx):
        """Voltage applied over [t_idx, t_idx+1), or None if not known (yet)."""
        u = self.applied.get(idx)
        if u is None and self.realtime:
            self.stats['voltage_missing'] += 1
            return self.last_u
        return u

    # ------------------------------------------------------------------ estimation
    def _process(self):
        comp = self.sc.delay_compensation
        while self.pending:
            idx = min(self.pending)
            first = idx if self.last_idx is None else self.last_idx
            if not self.realtime:                   # lockstep: wait for every voltage
                needed = range(first, idx + 1 if comp else idx)
                missing = [j for j in needed if j not in self.applied]
                if missing and self._lost_voltage(missing[0]):
                    continue                        # resynchronised: start again
                if missing:
                    return
            if idx - first > 1:
                self.stats['gaps'] += 1
            u_now = self.applied.get(idx) if comp else None
            pos, vel = self.pending.pop(idx)
            if self.last_idx is not None:
                for j in range(self.last_idx, idx):
                    u = self._voltage(j)
                    self.last_u = u
                    self.obs.predict(u)
            est = self.obs.correct(pos, vel)
            out_idx = idx
            if comp:
                if u_now is None:
                    u_now = self._voltage(idx)
                est = self.obs.lookahead(u_now)
                out_idx = idx + 1
            self.last_idx = idx
            self.stats['samples'] += 1
            self.cache = (out_idx, est, self.run_n)
            self.run_n += 1
            self._publish(*self.cache)

    def _lost_voltage(self, j):
        """Lockstep: voltage j can no longer come - the plant's applied-voltage stream
        (in order, reliable) already brought a later one: the loop ran on without this
        observer (it was restarted while the controller drove on its degraded law).
        Start again from the newest encoder sample."""
        if self.plant_max is None or self.plant_max <= j:
            return False                 # the plant's ordered stream may still bring it
        newest = max(self.pending)
        self.pending = {newest: self.pending[newest]}
        self.obs.reset()
        self.last_idx = None
        self.link_k = None
        self.run_n = 0
        self.stats['resyncs'] += 1
        self.get_logger().warn(f'voltage of sample {j} lost: restarting the estimate at '
                               f'sample {newest}')
        return True

    def _process_link(self):
        """Lockstep with an encoder-path link: the offline simulator's lagged observer.

        Sample m goes through the link; what arrives is sample j = m - d (or
        nothing). The observer is advanced to j with u_j-1, corrected with y_j
        (or coasts), and its estimate propagated over u_j .. u_m-1 to t_m.
        Every voltage used is one the plant applied before sample m."""
        d = self.d_enc
        while self.pending:
            m = min(self.pending)
            first = m if self.link_k is None else self.link_k + 1
            missing = [j for j in range(max(0, first - d - 1), m) if j not in self.applied]
            if missing and self._lost_voltage(missing[0]):
                continue
            if missing:
                return                               # wait for the voltages
            sample = self.pending.pop(m)
            for i in range(first, m + 1):
                if i != m:
                    self.stats['gaps'] += 1
                arrived = self.link.transmit(sample if i == m else None)
                j = i - d
                if j >= 1 and self.obs.x is not None:
                    self.obs.predict(self.applied[j - 1])
                if j < 0:
                    est = self.obs.coast()
                else:
                    est = self.obs.correct(*arrived) if arrived is not None else self.obs.coast()
                    if d:
                        est = self.obs.forecast([self.applied[q] for q in range(j, i)])
            self.link_k = m
            self.last_idx = m
            self.stats['samples'] += 1
            self.cache = (m, est, self.run_n)
            self.run_n += 1
            self._publish(*self.cache)

    def _publish(self, idx, est, age):
        """Estimate ``est`` stamped sample ``idx``; ``age``: estimates before it since
        the estimate (re)started, sent as time_from_start (age x ts) - the controller's
        watch recovers on it (supervisor.ObserverWatch)."""
        sc = self.sclock
        if self.first_sample is None:
            self.first_sample = idx         # this process's first (the launcher's outage)
        m = self._m_state                 # first: the controller waits for this one
        sc.to_msg(idx, m.header.stamp)
        set_point(m, est.position, est.velocity, est.acceleration, est.disturbance)
        sc.duration_to_msg(age, m.points[0].time_from_start)
        self.pub_state.publish(m)
        a = self._m_acc
        sc.to_msg(idx, a.header.stamp)
        a.accel.angular.z = est.acceleration
        self.pub_acc.publish(a)
        d = self._m_dist
        sc.to_msg(idx, d.header.stamp)
        d.wrench.torque.z = est.disturbance
        self.pub_dist.publish(d)

    def _publish_diagnostics(self):
        values = dict(self.stats)
        values['injected_encoder_losses'] = self.link.dropped
        values['loop_rate_hz'] = self.rate_meter.rate(self.stats['samples'])
        values['last_sample'] = -1 if self.last_idx is None else self.last_idx
        values['first_sample'] = -1 if self.first_sample is None else self.first_sample
        values.update(self.hop.summary('hop_encoder'))
        values['theta_hat'] = ' '.join(f'{v:.6g}' for v in self.obs.theta)
        level = DiagnosticStatus.OK
        msg = 'estimating' if self.last_idx is not None else 'waiting for the encoder'
        if self.stats['rejected_invalid'] or self.stats['voltage_missing']:
            level = DiagnosticStatus.WARN
            msg += '; invalid or missing inputs'
        publish_status(self.pub_diag, 'lamost_mount/observer', level, msg, values,
                       self.get_clock().now().to_msg())

    def close(self):
        pass


def main(args=None):
    return run_node(ObserverNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

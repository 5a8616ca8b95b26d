"""Controller node: reference generator + third-order HOSM (lamost_mount.hosm).

For each observer estimate stamped t (/mount/observer/state: position,
velocity, acceleration in one message) it computes s = theta_hat - k(t), s' = omega_hat - k'(t), s'' = a_hat - k''(t)
and publishes the drive voltage stamped t (the time from which it is meant to
act) and the reference k(t). With position_source = 'measured' it waits for
the encoder sample of the same stamp and uses the measured position for s.

Stale or out-of-order estimates are refused and counted; a repeated estimate
(the plant re-sent a sample) is answered with the same command.

It also reads the encoder: when the observer's estimate goes stale
(supervisor.ObserverWatch: observer_timeout_periods samples in realtime, four
re-sends of a sample by the plant in lockstep) it answers each encoder sample
with the degraded law (degraded_law, supervisor.DegradedLaw) and reports it on
/diagnostics (WARN 'DEGRADED'). Realtime: after observer_recovery_periods
fresh estimates in a row the nominal law takes over again. Lockstep: once
estimates come again the degraded law holds each encoder sample until its
estimate is there (the restarted observer sets the pace), and the nominal law
takes over on the estimate that is observer_recovery_periods estimates into
the observer's run (its age, time_from_start). Diagnostics
last_degraded_sample / recovered_at_sample show the hand-over (lockstep:
recovered_at_sample = last_degraded_sample + 1, the plant was not run ahead).

Run: ``ros2 run lamost_mount controller --ros-args --params-file config/default.yaml``
"""
import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..baselines import LevantDifferentiator, make_controller
from ..reference import make_reference
from ..scenario import CONTROLLER
from ..supervisor import DegradedLaw, ObserverWatch
from ..units import arcsec_to_rad, rad_to_arcsec
from .common import (DIAG_QOS, JOINT, PUB_QOS, TOPICS, publish_status, HopLatency,
                     joint_sample, ParamBinding, RateMeter, run_node, SampleClock, set_point, sub_qos,
                     trajectory_msg, trajectory_sample)

RUNTIME = ('baseline_tuning', 'hosm_gain', 'hosm_beta1', 'hosm_beta2', 'hosm_law', 'reference',
           'sine_amplitude_arcsec', 'sine_offset_arcsec', 'sine_omega',
           'slope_rate_arcsec_s', 'slope_offset_arcsec', 'tracking_rate_arcsec_s',
           'tracking_offset_arcsec')
KEEP = 50


class ControllerNode(Node):
    """HOSM position controller of the azimuth axis."""

    def __init__(self, **kwargs):
        kwargs.setdefault('parameter_overrides', [Parameter('use_sim_time', value=True)])
        super().__init__('controller', **kwargs)
        self.params = ParamBinding(self, CONTROLLER, runtime=RUNTIME,
                                   on_change=self._on_params)
        sc = self.sc = self.params.scenario
        if sc.position_source == 'measured' and sc.delay_compensation:
            from ..scenario import ConfigError
            raise ConfigError("parameter 'position_source' must be 'observer' with "
                              'delay_compensation (the measurement is a sample old)')
        if sc.controller in ('hosm_true_accel', 'hosm_levant') and sc.delay_compensation:
            from ..scenario import ConfigError
            raise ConfigError(f"parameter 'controller' {sc.controller!r} works without "
                              'delay_compensation only (its inputs are not predicted)')
        self.sclock = SampleClock(sc.rate_hz)
        self.ctrl = make_controller(sc)
        self.ref = make_reference(sc)
        self.measured = sc.position_source == 'measured'
        # study rows: HOSM fed Levant's differentiator on the encoder (no observer), or
        # fed the true acceleration from /mount/truth (the observer's upper bound)
        self.levant = (LevantDifferentiator.from_scenario(sc)
                       if sc.controller == 'hosm_levant' else None)
        self.true_accel = sc.controller == 'hosm_true_accel'
        self.truths = {}
        self.states, self.encs = {}, {}
        self.last_idx = None
        self.cache = None
        self.rate_meter = RateMeter()
        self.first_sample = None             # first sample this process published
        self.hop = HopLatency()              # /mount/observer/state publish -> take
        self.err_sum2 = 0.0
        self.err_n = 0
        self.stats = dict(commands=0, rejected_invalid=0, rejected_stale=0, duplicates=0,
                          rejected_future=0, rejected_absurd=0, degraded_commands=0,
                          last_degraded_sample=-1, recovered_at_sample=-1)
        self.watch = ObserverWatch(sc.observer_timeout_periods, sc.observer_recovery_periods,
                                   lockstep=sc.mode == 'lockstep', ts=sc.ts)
        self.fallback = DegradedLaw(sc.degraded_law, sc)
        self.held = None                 # lockstep, degraded: (idx, pos, vel) waiting
        self.u_avg = 0.0                     # mean nominal command (bumpless take-over)
        self.avg_gain = DegradedLaw.average_gain(sc.ts)
        self.pos_limit = arcsec_to_rad(sc.encoder_position_limit_arcsec)
        self.speed_limit = arcsec_to_rad(sc.encoder_speed_limit_arcsec_s)
        self.lead = 1 if sc.delay_compensation else 0
        # the watch guards the laws that need the observer (not HOSM + Levant)
        self.uses_observer = sc.controller != 'hosm_levant'
        self.pub_cmd = self.create_publisher(Vector3Stamped, TOPICS['drive_voltage'],
                                             PUB_QOS)
        self.pub_ref = self.create_publisher(JointTrajectory, TOPICS['reference'], PUB_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        self.create_subscription(JointTrajectory, TOPICS['observer_state'], self._on_state,
                                 sub_qos(self.sc))
        self.create_subscription(JointState, TOPICS['encoder'], self._on_encoder,
                                 sub_qos(self.sc))
        if self.true_accel:
            self.create_subscription(JointTrajectory, TOPICS['truth'], self._on_truth,
                                     sub_qos(self.sc))
        self._m_cmd = Vector3Stamped()
        self._m_ref = trajectory_msg()
        self._m_cmd.header.frame_id = JOINT
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_params(self, sc, changes):
        self.ctrl = make_controller(sc)
        self.ref = make_reference(sc)
        self.sc = sc
        self.get_logger().info(f'applied at runtime: {changes}')

    # ------------------------------------------------------------------ inputs
    def _store(self, table, idx, value):
        if self.last_idx is not None and idx < self.last_idx:
            self.stats['rejected_stale'] += 1
            return
        if self.last_idx is not None and idx == self.last_idx:
            trigger = self.encs if self.levant is not None else self.states
            if self.cache is not None and table is trigger:
                self.stats['duplicates'] += 1
                self._publish(*self.cache)
            return
        table[idx] = value
        if len(table) > KEEP:
            del table[min(table)]
        self._try(idx)

    def _on_state(self, msg, info):
        self.hop.add(info)
        sample = trajectory_sample(msg)
        if sample is None:
            self.stats['rejected_invalid'] += 1
            return
        idx = self.sclock.index(msg.header.stamp)
        newest = self.watch.last_encoder
        if newest is not None and idx > newest + 2 + self.lead:
            self.stats['rejected_future'] += 1       # no such encoder sample yet
            return
        k = idx - self.lead                          # the encoder sample it derives from
        if not self.watch.degraded:
            self.watch.note_state(k, time.monotonic())
            self._store(self.states, idx, sample)
            return
        age = self.sclock.samples(msg.points[0].time_from_start)
        recovered = self.watch.note_state(k, time.monotonic(), age=age)
        if recovered:
            self.fallback.release()
            self.get_logger().info(f'observer estimates fresh again at sample {k}: '
                                   'nominal law')
        held = self.held
        if not recovered:
            if held is not None and held[0] == k:
                self._degraded_answer(*held)         # lockstep: it waited for this one
            return                                   # else: this sample was answered
        # recovered: the nominal law answers from here - a sample waiting for its
        # estimate goes to it (this estimate, or a later one it now waits for)
        self.held = None
        self.stats['recovered_at_sample'] = k
        if held is not None and self.measured:
            self._store(self.encs, held[0], held[1])
        if self.last_idx is None or idx > self.last_idx:
            self._store(self.states, idx, sample)

    def _on_truth(self, msg):
        sample = trajectory_sample(msg)
        if sample is None:
            self.stats['rejected_invalid'] += 1
            return
        self._store(self.truths, self.sclock.index(msg.header.stamp), sample[2])

    def _on_encoder(self, msg):
        sample = joint_sample(msg)
        if sample is None:
            self.stats['rejected_invalid'] += 1
            return
        pos, vel = sample
        if abs(pos) > self.pos_limit or abs(vel) > self.speed_limit:
            self.stats['rejected_absurd'] += 1
            return
        idx = self.sclock.index(msg.header.stamp)
        cmd = idx + self.lead                # stamp of a command answering it
        if self.last_idx is not None and cmd < self.last_idx:
            self.stats['rejected_stale'] += 1
            return
        first = self.watch.last_encoder is None or idx > self.watch.last_encoder
        ref = self.ref.derivatives(idx * self.sclock.ts)
        if first:
            self.fallback.observe(ref, pos, vel)
        if not self.uses_observer:
            self.watch.last_encoder = max(idx, self.watch.last_encoder or idx)
        was = self.watch.degraded
        if self.uses_observer and self.watch.note_encoder(idx, time.monotonic()):
            if not was:
                self.held = None
                self.get_logger().warn(f'observer estimate stale at sample {idx}: '
                                       f'degraded law {self.sc.degraded_law!r}')
            if cmd == self.last_idx:
                if self.cache is not None:
                    self.stats['duplicates'] += 1
                    self._publish(*self.cache)
                return
            if self.watch.wait_for_estimate(idx):
                self.held = (idx, pos, vel)          # lockstep: the observer sets the pace
                return
            self._degraded_answer(idx, pos, vel)
            return
        if self.measured or self.levant is not None:
            self._store(self.encs, idx, pos)

    def _degraded_answer(self, idx, pos, vel):
        """The degraded law's command for encoder sample idx (supervisor.DegradedLaw)."""
        self.held = None
        cmd = idx + self.lead
        ref_cmd = self.ref.derivatives(cmd * self.sclock.ts)
        u = self.fallback.compute(ref_cmd, pos, vel, self.u_avg)
        self.stats['degraded_commands'] += 1
        self.stats['last_degraded_sample'] = idx
        self._answer(cmd, u, ref_cmd, pos)

    # ------------------------------------------------------------------ control
    def _try(self, idx):
        ref = self.ref.derivatives(idx * self.sclock.ts)
        if self.levant is not None:
            if idx not in self.encs:
                return
            z0, z1, z2 = self.levant.update(self.encs.pop(idx) - ref[0])
            pos, vel, acc = ref[0] + z0, ref[1] + z1, ref[2] + z2
        else:
            if idx not in self.states:
                return
            if self.measured and idx not in self.encs:
                return
            if self.true_accel and idx not in self.truths:
                return
            pos, vel, acc, _ = self.states.pop(idx)
            if self.measured:
                pos = self.encs.pop(idx)
            if self.true_accel:
                acc = self.truths.pop(idx)
        u = self.ctrl.compute(ref, pos, vel, acc)
        self.u_avg += self.avg_gain * (u - self.u_avg)
        self._answer(idx, u, ref, pos)

    def _answer(self, idx, u, ref, pos):
        self.last_idx = idx
        for table in (self.states, self.encs, self.truths):
            for key in [k for k in table if k <= idx]:
                del table[key]
        self.stats['commands'] += 1
        if idx * self.sclock.ts >= self.sc.settle_s:
            self.err_sum2 += (pos - ref[0]) ** 2
            self.err_n += 1
        self.cache = (idx, u, ref)
        self._publish(idx, u, ref)

    def _publish(self, idx, u, ref):
        if self.first_sample is None:
            self.first_sample = idx         # this process's first (the launcher's outage)
        m = self._m_cmd
        self.sclock.to_msg(idx, m.header.stamp)
        m.vector.x = u
        self.pub_cmd.publish(m)
        r = self._m_ref
        self.sclock.to_msg(idx, r.header.stamp)
        set_point(r, ref[0], ref[1], ref[2])
        self.pub_ref.publish(r)

    def _publish_diagnostics(self):
        values = dict(self.stats)
        values['loop_rate_hz'] = self.rate_meter.rate(self.stats['commands'])
        values['last_sample'] = -1 if self.last_idx is None else self.last_idx
        values['first_sample'] = -1 if self.first_sample is None else self.first_sample
        values['estimated_tracking_error_rms_arcsec'] = (
            rad_to_arcsec(math.sqrt(self.err_sum2 / self.err_n)) if self.err_n else 0.0)
        values.update(self.hop.summary('hop_state'))
        values['reference'] = self.sc.reference
        values['hosm_law'] = self.sc.hosm_law
        values['degraded'] = self.watch.degraded
        values['degraded_entries'] = self.watch.entries
        values['degraded_from_sample'] = -1 if self.watch.entry_k is None else self.watch.entry_k
        values['degraded_exits'] = self.watch.exits
        values['degraded_law'] = self.sc.degraded_law
        level = DiagnosticStatus.OK
        msg = 'tracking' if self.last_idx is not None else 'waiting for the observer'
        if self.watch.degraded:
            level = DiagnosticStatus.WARN
            msg = f'DEGRADED: observer estimate stale, {self.sc.degraded_law} law on the encoder'
        if self.stats['rejected_invalid']:
            level = DiagnosticStatus.WARN
            msg += '; invalid estimates refused'
        publish_status(self.pub_diag, 'lamost_mount/controller', level, msg, values,
                       self.get_clock().now().to_msg())

    def close(self):
        pass


def main(args=None):
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

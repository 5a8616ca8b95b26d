"""Controller node: the control path (core/loop/control.py) - reference + HOSM law.

For each observer estimate (/mount/observer/state) it publishes the drive voltage
on /mount/drive_voltage (a voltage drive; a current drive's torque on
/mount/drive_torque) stamped with the sample it acts from, and the reference
on /mount/reference. It also reads the encoder: while the observer's estimate is
stale it answers each encoder sample with the degraded law and reports DEGRADED
on /diagnostics (docs/robustness.md). ``hosm_true_accel`` also reads /mount/truth.

Run: ``ros2 run lamost_mount controller --ros-args --params-file config/default.yaml``
"""
from collections import deque
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt64
from trajectory_msgs.msg import JointTrajectory

from ..core.config import CONTROLLER
from ..core.loop.axes import Joined
from ..core.loop.control import ControlPath
from .diagnostics import HopLatency, LoopLog, RateMeter, Trace, WakeLatency, publish_status
from .wire import TrajectoryBatch, Wire
from .messages import TOPICS, SampleClock
from .interfaces import COMMAND, OPS
from .operations_wire import operated_programs, operated_references, plan_of
from .loop_node import LoopNode
from .params import ParamBinding
from .qos import ACK_QOS, DIAG_QOS, PLAN_QOS, PUB_QOS, sub_qos
from .runtime import run_node, take_all
from .trajectory_input import TrajectoryInput

WATCH_S = 0.05       # the encoder is taken at least this often without estimates
FLUSH_IDLE_S = 0.5   # a reference batch waiting this long without a new sample is sent


class ControllerNode(LoopNode):
    """HOSM position controller of the mount's axes (one control path per axis)."""

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        self.params = ParamBinding(self, CONTROLLER, on_change=self._on_params,
                                   refuse=self._refuse)
        sc = self.sc = self.params.scenario
        self.chain = sc.mode == 'lockstep'
        self.sclock = SampleClock(sc.rate_hz)
        # one control path per axis, the commands joined per sample (core/loop/axes.py)
        self.programs = operated_programs(sc)
        refs = operated_references(sc, self.programs)
        self.paths = [ControlPath(s, reference=ref)
                      for s, ref in zip(sc.axis_scenarios(), refs)]
        self.path = self.paths[0]            # the first axis's: watch, state source
        self.tracks = TrajectoryInput(self, sc.axis_scenarios(), [
            p.ref for p in self.paths] if sc.reference == 'trajectory' else None,
            operated=sc.operations)
        self.join = Joined(len(self.paths))
        self.wire = Wire(sc.axis_names)
        self.ref_batch = TrajectoryBatch(self.wire, 'reference', sc.evaluation_batch,
                                         self.sclock)
        self._last_index = sc.n_steps - 1
        self._ref_added = 0.0                # monotonic time of the newest reference
        self.first_sample = None             # first sample this process published
        self.rate_meter = RateMeter()
        self.hop = HopLatency()              # /mount/observer/state publish -> take
        self.wake = WakeLatency()            # /mount/observer/state received -> taken
        self.trace = Trace('controller')
        self.log = LoopLog(self)
        self.pub_cmd = self.create_publisher(Vector3Stamped, TOPICS[COMMAND[sc.drive_mode]],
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
        # law, and is taken with each estimate and at least every watch period: it
        # never wakes the process on its own
        passive = self.path.source != 'levant' and not self.path.measured
        self.passive_subscriptions = {self.encoder} if passive else set()
        self._encoders = deque()             # passive: taken, not yet given to the path
        self.watch_ns = int(min(WATCH_S, sc.observer_timeout_periods * sc.ts / 2) * 1e9)
        self.last_take_ns = time.monotonic_ns()
        if self.path.source == 'truth':
            self.create_subscription(JointTrajectory, TOPICS['truth'], self._on_truth, qos,
                                     raw=True)
        self._degraded = False
        self.plans_taken = self.late_plans = 0
        if sc.operations:
            # the drive's plans (ros/operations_host.py): into the programs, acknowledged
            self.pub_ack = self.create_publisher(UInt64, OPS['plan_ack'], ACK_QOS)
            self.ack = UInt64()
            self.create_subscription(JointTrajectory, OPS['plan'], self._on_plan, PLAN_QOS)
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _refuse(self, sc, changes):
        """A star track is computed at start-up (astropy: about a second): a
        switch to it while running would stall the loop."""
        if 'reference' in changes and sc.reference == 'star' != self.sc.reference:
            return ("parameter 'reference': 'star' is set at start-up only (its track is "
                    'computed when the node starts); restart the node to change it')
        if 'reference' in changes and 'trajectory' in (sc.reference, self.sc.reference):
            return ("parameter 'reference': 'trajectory' is set at start-up only (the "
                    'trajectory input follows the points it was given)')
        return None

    def _on_params(self, sc, changes):
        for path, sc_axis in zip(self.paths, sc.axis_scenarios()):
            path.retune(sc_axis)
        self.sc = sc
        self.get_logger().info(f'applied at runtime: {changes}')

    # ------------------------------------------------------------------ inputs
    def _take_encoder(self, upto=None):
        """Take the encoder samples that came and give the path those up to sample
        ``upto`` (None: all). The later ones wait for their estimate or for the watch's
        deadline: a process catching up on its queue takes samples whose estimates
        are right behind them, and must not call the observer stale for that."""
        self.last_take_ns = time.monotonic_ns()
        if not self.passive_subscriptions:
            return
        take_all(self.encoder, 1000)
        q = self._encoders
        while q and (upto is None or q[0][0] <= upto):
            idx, samples = q.popleft()
            now = time.monotonic()
            self._publish([p.encoder(idx, *pv[:2], now=now)
                           for p, pv in zip(self.paths, samples)])

    def deadline_ns(self):
        """No estimate for watch_ns: take the encoder (the watch may call the observer
        stale and the degraded law answer)."""
        return self.last_take_ns + self.watch_ns if self.passive_subscriptions else None

    def on_deadline(self):
        self._take_encoder()

    def _on_state(self, data, info):
        """An estimate. While the observer is trusted its command goes out first and the
        encoder (for the watch and the degraded law) is taken right behind it; while
        degraded the encoder first (the degraded law may be waiting for this sample's)."""
        first = self.path.watch.degraded
        if first:
            self._take_encoder()
        idx = self._estimate(data, info)
        if not first:
            self._take_encoder(None if idx is None else idx - self.path.lead)

    def _estimate(self, data, info):
        """The estimate's command; returns the sample it is stamped (None: refused)."""
        self.hop.add(info)
        self.wake.add(info)
        sample = self.wire.point(data)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return None
        ns, points, age_ns = sample
        idx, age, now = self.sclock.index_ns(ns), self.sclock.index_ns(age_ns), time.monotonic()
        self.trace('state_taken', idx)
        self.tracks.at_sample(idx, self.sc.ts)
        self._publish([p.estimate(idx, *pt[:3], age=age, now=now)
                       for p, pt in zip(self.paths, points)])
        return idx

    def _on_plan(self, msg):
        """A plan of the drive: added to the programs of its joints, then acknowledged
        (the sequence number of the newest taken); one for a sample already answered
        takes effect on arrival (counted: late_plans)."""
        try:
            seq, plan = plan_of(msg, self.sc.rate_hz)
        except ValueError as exc:
            self.path.stats['rejected_invalid'] += 1
            self.log('plan', 'warning', f'refused a plan: {exc}')
            return
        if seq <= self.plans_taken:
            return                           # a plan kept for a late joiner, taken already
        for program in self.programs:
            program.add(plan)
        last = self.path.last_idx
        self.late_plans += last is not None and plan.k_eff <= last
        self.plans_taken = seq
        self.ack.data = seq
        self.pub_ack.publish(self.ack)

    def _on_encoder(self, data):
        sample = self.wire.joint(data)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        idx = self.sclock.index_ns(sample[0])
        if self.passive_subscriptions:
            self._encoders.append((idx, sample[1]))     # given to the path by _take_encoder
            return
        self.tracks.at_sample(idx, self.sc.ts)
        now = time.monotonic()
        self._publish([p.encoder(idx, *pv[:2], now=now)
                       for p, pv in zip(self.paths, sample[1])])

    def _on_truth(self, data):
        sample = self.wire.point(data)
        if sample is None:
            self.path.stats['rejected_invalid'] += 1
            return
        idx = self.sclock.index_ns(sample[0])
        self._publish([p.truth(idx, pt[2]) for p, pt in zip(self.paths, sample[1])])

    # ------------------------------------------------------------------ outputs
    def _publish(self, commands):
        """``commands``: per axis, what its path returned. Each sample every axis has
        answered: one drive command (the plant waits for it), then the reference."""
        self._log_watch()
        w = self.wire
        for idx, cmds in self.join.add(commands):
            if self.first_sample is None:
                self.first_sample = idx      # this process's first (the launcher's outage)
            ns = self.sclock.stamp_ns(idx)
            self.pub_cmd.publish(w.voltages(ns, [c.volts for c in cmds]))
            self.trace('command_out', idx)
            refs = [tuple(c.ref[:3]) for c in cmds]
            self.later.append(lambda idx=idx, refs=refs: self._send_reference(idx, refs))

    def _send_reference(self, idx, refs):
        """The reference of sample idx, in its batch (evaluation_batch); the run's last
        sample ends its batch."""
        self._ref_added = time.monotonic()
        self._publish_reference(self.ref_batch.add(idx, refs))
        if idx >= self._last_index:
            self._publish_reference(self.ref_batch.flush())

    def _publish_reference(self, messages):
        for data in messages:
            self.pub_ref.publish(data)

    def _log_watch(self):
        degraded = self.path.watch.degraded
        if degraded != self._degraded:
            self._degraded = degraded
            w = self.path.watch
            if degraded:
                self.log('watch', 'warning', f'observer estimate stale at sample '
                         f'{w.entry_k}: degraded law {self.sc.degraded_law!r}')
            else:
                self.log('watch', 'info', 'observer estimates fresh again at sample '
                         f"{self.path.stats['recovered_at_sample']}: nominal law")

    def _publish_diagnostics(self):
        self.log.flush()
        if self.ref_batch.pending and time.monotonic() - self._ref_added > FLUSH_IDLE_S:
            # no sample came for a while: send what waits
            self._publish_reference(self.ref_batch.flush())
        p, w = self.path, self.path.watch
        stats = {k: sum(q.stats[k] for q in self.paths) if not k.endswith('_sample')
                 else p.stats[k] for k in p.stats}
        values = dict(stats, loop_rate_hz=self.rate_meter.rate(p.stats['commands']),
                      last_sample=-1 if p.last_idx is None else p.last_idx,
                      first_sample=-1 if self.first_sample is None else self.first_sample,
                      estimated_tracking_error_rms_arcsec=p.tracking_error_rms_arcsec(),
                      reference=self.sc.reference, hosm_law=self.sc.hosm_law,
                      hosm_gain=self.sc.hosm_gain, degraded=w.degraded,
                      degraded_entries=w.entries, degraded_exits=w.exits,
                      degraded_from_sample=-1 if w.entry_k is None else w.entry_k,
                      degraded_law=self.sc.degraded_law, unmatched_samples=self.join.unmatched,
                      plans_taken=self.plans_taken, late_plans=self.late_plans,
                      **self.hop.summary('hop_state'), **self.wake.summary('wake'),
                      **self.tracks.status())
        for other in self.paths[1:]:
            values[f'estimated_tracking_error_rms_arcsec_{other.sc.axis}'] = \
                other.tracking_error_rms_arcsec()
        level = DiagnosticStatus.OK
        msg = 'tracking' if p.last_idx is not None else 'waiting for the observer'
        if w.degraded:
            level = DiagnosticStatus.WARN
            msg = f'DEGRADED: observer estimate stale, {self.sc.degraded_law} law on the encoder'
        if stats['rejected_invalid']:
            level = DiagnosticStatus.WARN
            msg += '; invalid estimates refused'
        publish_status(self.pub_diag, 'lamost_mount/controller', level, msg, values,
                       self.sclock.to_msg(max(p.last_idx or 0, 0), Time()))

    def close(self):
        self.tracks.close()
        self.trace.write()


def main(args=None):
    return run_node(ControllerNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

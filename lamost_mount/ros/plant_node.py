"""Plant node: the drive path (core/loop/drive.py) behind /mount/encoder and
/mount/drive_voltage. Owns simulated time and publishes /clock.

lockstep: publish sample k (encoder first, then applied voltage, /clock,
    truth), wait for the command answering it, apply it, step, publish k+1. A
    sample is re-sent every WATCHDOG_S while no command comes.
realtime: sample k is due at origin + k / rate_hz (absolute schedule, the
    monotonic clock); at each tick the drive applies the newest valid command
    and publishes the sample; commands are taken as they arrive.

With checkpoint_file set the drive's state is saved every checkpoint_every
samples; a plant started while that file exists resumes from it, replaying the
controller's commands from their transient-local history (docs/robustness.md).

Run: ``ros2 run lamost_mount plant --ros-args --params-file config/default.yaml``
"""
import os
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..core.config import PLANT
from ..core.loop.checkpoint import load_checkpoint, save_checkpoint
from ..core.loop.drive import DrivePath
from .diagnostics import HopLatency, percentiles, publish_status
from .messages import JOINT, TOPICS, SampleClock, set_point, trajectory_msg
from .params import ParamBinding
from .qos import CLOCK_QOS, DIAG_QOS, PUB_QOS, sub_qos
from .plant_resume import Resume
from .runtime import run_node

WATCHDOG_S = 0.25              # lockstep: re-send a sample after this long
START_SETTLE_S = 0.5           # the matched graph must hold this long before the start
END_GRACE_NS = 50_000_000      # realtime: commands still in flight for the last samples


class PlantNode(Node):
    """The mount servo plant with its encoder."""

    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        sc = self.sc = ParamBinding(self, PLANT).scenario
        self.sclock = SampleClock(sc.rate_hz)
        self.ts_ns = self.sclock.stamp_ns(1)
        self.drive = DrivePath(sc)
        self.lead = 1 if sc.delay_compensation else 0     # command stamp = sample + lead
        self.started = self.finished = False
        self.origin_ns = None                # realtime: sample k due at origin + k ts
        self.tick_stats = dict(late_ticks=0, max_lateness_us=0.0)
        self._pub_ns = {}                    # sample -> monotonic ns of its encoder
        self.latency = HopLatency().samples  # encoder publish -> command, per sample [us]
        self.hop = HopLatency()              # /mount/drive_voltage publish -> take
        self.wall = [None, None]             # run start, end (monotonic s)
        self._progress = (0, time.monotonic())
        self._graph_mark = None
        self.k0 = 0                          # first sample of this process (resume)
        self.pub_enc = self.create_publisher(JointState, TOPICS['encoder'], PUB_QOS)
        self.pub_app = self.create_publisher(Vector3Stamped, TOPICS['applied_voltage'],
                                             PUB_QOS)
        self.pub_truth = self.create_publisher(JointTrajectory, TOPICS['truth'], PUB_QOS)
        self.pub_clock = self.create_publisher(ClockMsg, TOPICS['clock'], CLOCK_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        self.create_subscription(Vector3Stamped, TOPICS['drive_voltage'], self._on_command,
                                 sub_qos(sc))
        self.resume = None
        if sc.checkpoint_file and os.path.exists(sc.checkpoint_file):
            self._load(sc.checkpoint_file)
        self._m_enc, self._m_app = JointState(name=[JOINT]), Vector3Stamped()
        self._m_truth, self._m_clock = trajectory_msg(), ClockMsg()
        self._m_enc.header.frame_id = self._m_app.header.frame_id = JOINT
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self._start_timer = self.create_timer(0.02, self._try_start, clock=steady)
        if not self.drive.realtime:
            self.create_timer(WATCHDOG_S, self._watchdog, clock=steady)

    # ------------------------------------------------------------------ start-up
    def _graph_settled(self):
        """An observer listens and a controller can answer, and that graph has held
        for START_SETTLE_S (discovery is two-sided: a reader this writer counts may
        not yet take its first samples)."""
        graph = (self.pub_enc.get_subscription_count(),
                 self.count_publishers(TOPICS['drive_voltage']))
        now = time.monotonic()
        if graph[0] < 1 or graph[1] < 1:
            self._graph_mark = None
            return False
        if self._graph_mark is None or self._graph_mark[0] != graph:
            self._graph_mark = (graph, now)
        return now - self._graph_mark[1] >= START_SETTLE_S

    def _try_start(self):
        if self.started or not self._graph_settled():
            return
        if self.resume is not None and not self.resume.complete():
            return
        self.started = True
        self._start_timer.cancel()
        self.wall[0] = time.monotonic()
        self.get_logger().info(f'starting {self.sc.mode} run: {self.drive.n_steps} samples '
                               f'at {self.sc.rate_hz:g} Hz')
        if self.resume is not None:
            self._replay()
        if self.drive.realtime:
            self.origin_ns = time.monotonic_ns() + 10 * self.ts_ns - self.drive.k * self.ts_ns
        else:
            self._publish_sample()

    # ------------------------------------------------------------------ restart
    def _load(self, path):
        with open(path, 'rb') as fh:
            self.drive.restore(load_checkpoint(fh))
        self.k0 = self.drive.k
        self.resume = Resume(self, self.sclock, self.lead)

    def _replay(self):
        first = self.drive.k
        for j, truth, applied in self.drive.replay(self.resume.take()):
            self._send_truth(j, truth)              # the dead process may not have
            if applied is not None:                 # published these
                self._publish_applied(j, applied)
        self.k0 = self.drive.k
        self.resume = None
        self.get_logger().warn(f'resumed from the checkpoint at sample {first}, replayed '
                               f'{self.drive.k - first} commands: continuing at sample '
                               f'{self.drive.k}')

    def _maybe_checkpoint(self):
        if self.sc.checkpoint_file and self.drive.k % self.sc.checkpoint_every == 0:
            save_checkpoint(self.sc.checkpoint_file, self.drive.state())

    # ------------------------------------------------------------------ publishing
    def _publish_sample(self, applied_prev=None):
        """Lockstep: sample k - the encoder first (the loop waits for it), then the
        applied voltage(s), /clock and the truth."""
        k = self.drive.k
        s = self._sample = self.drive.measure()
        self._send_encoder(k)
        if applied_prev is not None:
            self._publish_applied(k - 1, applied_prev)
        line = self.drive.line_voltage()
        if line is not None:
            self._publish_applied(k, line)
        self._publish_clock(k)
        self._send_truth(k, s.truth)

    def _send_encoder(self, k):
        m, s = self._m_enc, self._sample
        self.sclock.to_msg(k, m.header.stamp)
        m.position, m.velocity = [s.position], [s.velocity]
        self._pub_ns.setdefault(k, time.monotonic_ns())
        self.pub_enc.publish(m)

    def _send_truth(self, k, tr):
        t = self._m_truth
        self.sclock.to_msg(k, t.header.stamp)
        set_point(t, tr.theta, tr.omega, tr.accel, tr.disturbance)
        self.pub_truth.publish(t)

    def _publish_applied(self, k, u):
        m = self._m_app
        self.sclock.to_msg(k, m.header.stamp)
        m.vector.x = u
        self.pub_app.publish(m)

    def _publish_clock(self, k):
        if k % self.sc.clock_every == 0:
            self._m_clock.clock = self.sclock.to_msg(k, self._m_clock.clock)
            self.pub_clock.publish(self._m_clock)

    def _note_latency(self, idx):
        t = self._pub_ns.pop(idx, None)
        if t is not None:
            self.latency.append((time.monotonic_ns() - t) / 1000.0)
        if len(self._pub_ns) > 2000:                 # samples never answered
            for key in sorted(self._pub_ns)[:1000]:
                del self._pub_ns[key]

    # ------------------------------------------------------------------ commands
    def _on_command(self, msg, info):
        self.hop.add(info)
        u, drive = msg.vector.x, self.drive
        refused = drive.check(u)
        if refused:
            drive.stats[refused] += 1
            return
        idx = self.sclock.index(msg.header.stamp) - self.lead     # sample it answers
        drive.stats['commands'] += 1
        if drive.realtime:
            refused = drive.offer(idx, u)
            if refused:
                drive.stats[refused] += 1
            elif drive.latest is not None and drive.latest[0] == idx:
                self._note_latency(idx)
            return
        if self.finished or not self.started:
            return
        if idx != drive.k:
            drive.stats['rejected_future' if idx > drive.k else 'rejected_stale'] += 1
            return
        self._note_latency(idx)
        self._step_lockstep(u)

    def _step_lockstep(self, u):
        applied_prev = self.drive.apply(u)
        self._maybe_checkpoint()
        if self.drive.finished:
            if applied_prev is not None:
                self._publish_applied(self.drive.k - 1, applied_prev)
            self._finish()
            return
        self._publish_sample(applied_prev)

    def _watchdog(self):
        if not self.started or self.finished:
            return
        k, t = self._progress
        now = time.monotonic()
        if self.drive.k != k:
            self._progress = (self.drive.k, now)
        elif now - t >= WATCHDOG_S:
            self.drive.stats['resent'] += 1
            if self.drive.n_delay > 0:
                self._publish_applied(k, self.drive.u_next)
            self._send_encoder(k)
            self._send_truth(k, self._sample.truth)
            self._progress = (k, now)

    # ------------------------------------------------------------------ realtime
    def deadline_ns(self):
        """Realtime: when the next tick is due (runtime.Runtime waits for it)."""
        if self.origin_ns is None or self.finished:
            return None
        due = self.origin_ns + self.drive.k * self.ts_ns
        return due + END_GRACE_NS if self.drive.finished else due

    def on_deadline(self):
        if self.drive.finished:
            self._finish()
            return
        k = self.drive.k
        late_us = (time.monotonic_ns() - self.origin_ns - k * self.ts_ns) / 1000.0
        self.tick_stats['late_ticks'] += late_us > self.ts_ns / 2000.0
        self.tick_stats['max_lateness_us'] = max(self.tick_stats['max_lateness_us'], late_us)
        u, entered = self.drive.tick()
        if entered:
            self.get_logger().warn(f'no command for {self.sc.command_timeout_periods} '
                                   'samples: safe state (0 V)')
        self._publish_applied(k, u)          # first: the observer's prediction needs it
        self._sample = s = self.drive.measure()
        self._send_encoder(k)
        self.drive.published = k
        self._publish_clock(k)
        self._send_truth(k, s.truth)
        self.drive.advance(u)
        self._maybe_checkpoint()

    # ------------------------------------------------------------------ end
    def _finish(self):
        self.finished = True
        self.wall[1] = time.monotonic()
        self.drive.finish()
        self.get_logger().info(f'finished {self.drive.n_steps} samples: {self.drive.stats}')
        self._publish_diagnostics()

    def _publish_diagnostics(self):
        drive, now = self.drive, time.monotonic()
        run_s = ((self.wall[1] or now) - self.wall[0]) if self.wall[0] else 0.0
        values = dict(mode=self.sc.mode, sample=drive.k, sim_time_s=drive.k * drive.ts,
                      started=self.started, finished=self.finished, rate_hz=self.sc.rate_hz,
                      achieved_rate_hz=(drive.k - self.k0) / max(run_s, 1e-9),
                      wall_time_s=run_s, voltage_clamped=drive.plant.clamped,
                      safe_state=drive.safe_state, applied_voltage=drive.plant.u,
                      injected_command_losses=drive.link.dropped,
                      answered_commands=drive.answered,
                      first_command_tick=drive.first_command_tick, **drive.stats,
                      **self.tick_stats)
        if self.origin_ns is not None and not self.finished:
            values['schedule_origin_ns'] = self.origin_ns
            due = self.origin_ns + drive.k * self.ts_ns      # how far behind the schedule
            values['schedule_lag_s'] = max(0.0, (time.monotonic_ns() - due) / 1e9)
        values.update(percentiles(self.latency, 'loop_latency'))
        values.update(self.hop.summary('hop_command'))
        publish_status(self.pub_diag, 'lamost_mount/plant', *self._level(), values,
                       self.sclock.to_msg(drive.k, Time()))

    def _level(self):
        msg = 'finished' if self.finished else ('running' if self.started else
                                                 'waiting for observer and controller')
        st = self.drive.stats
        if self.drive.safe_state:
            return DiagnosticStatus.ERROR, msg + '; SAFE STATE: no valid command, drive at 0 V'
        if st['rejected_nonfinite'] or st['rejected_future'] or st['rejected_absurd']:
            return DiagnosticStatus.WARN, msg + '; invalid commands refused'
        return DiagnosticStatus.OK, msg

    def close(self):
        pass


def main(args=None):
    return run_node(PlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

"""Plant node: integrates the mount (lamost_mount.plant) and publishes the encoder.

Owns simulated time in both modes and publishes /clock (t_k = k / rate_hz).

lockstep: publish sample k (encoder, truth), wait for the command answering it
    (``drive_voltage`` stamped t_k, or t_k+1 with delay_compensation), apply it
    (after command_delay_steps samples), step to k+1, publish. Reproduces the
    offline simulator. A watchdog re-sends sample k if no command comes.
realtime: a thread ticks at t0 + k/rate_hz on the monotonic clock (absolute
    schedule, no drift); at each tick it applies the newest valid command
    (zero-order hold), publishes sample k and integrates to k+1. Commands that
    are not there in time are counted as late; those that never come as missed.

Every command is validated: non-finite, future-stamped or stale ones are
refused and counted; the voltage is clamped to +-voltage_limit and, with
voltage_rate_limit, slew-limited (what is applied is published on
/mount/applied_voltage).

Restart: with checkpoint_file set, the whole state (plant, encoder and wind
random streams, command path, counters) is pickled there every
checkpoint_every samples. A plant started while that file exists resumes:
it loads it, reads the controller's last commands from its transient-local
history (1000 samples) and replays them up to the newest, then publishes the
next sample - in lockstep the run goes on exactly as if the plant had never
died (tested against the offline simulator); in realtime each replayed sample
gets the command that answered the one before (the graph's one-sample
transport delay), so the resumed state is close to, not identical with, the
lost one, and the simulated mount stood still while the node was down.

Run: ``ros2 run lamost_mount plant --ros-args --params-file config/default.yaml``
"""
from collections import deque
import os
import pickle
import threading
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..encoder import Encoder
from ..link import HeldQueue, LossyLink
from ..plant import MountPlant
from ..scenario import PLANT
from ..units import arcsec_to_rad
from ..wind import make_rng
from .common import (CLOCK_QOS, DIAG_QOS, JOINT, PUB_QOS, RECORD_QOS, TOPICS, publish_status, finite,
                     HopLatency, ParamBinding, run_node, SampleClock, set_point, sub_qos,
                     trajectory_msg)

WATCHDOG_S = 0.25              # lockstep: re-send a sample after this long
START_SETTLE_S = 0.5           # the matched graph must hold this long before the start


class CheckpointUnpickler(pickle.Unpickler):
    """Unpickles a checkpoint, refusing every global but the types a plant state
    is made of (an exact list: the plant's classes, deque, numpy arrays and
    random streams): a foreign file at checkpoint_file cannot run code
    (os.system, eval, the package's process launcher, ...) - it raises
    pickle.UnpicklingError naming what it asked for."""

    NUMPY = {('numpy', 'dtype'), ('numpy', 'ndarray'),
             ('numpy._core.numeric', '_frombuffer'), ('numpy.core.numeric', '_frombuffer'),
             ('numpy._core.multiarray', '_reconstruct'),
             ('numpy.core.multiarray', '_reconstruct'),
             ('numpy.random._pickle', '__bit_generator_ctor'),
             ('numpy.random._pickle', '__generator_ctor'),
             ('numpy.random.bit_generator', 'SeedSequence'),
             ('numpy.random.bit_generator', '__pyx_unpickle_SeedSequence'),
             ('numpy.random._pcg64', 'PCG64'), ('numpy.random._pcg64', 'PCG64DXSM'),
             ('numpy.random._mt19937', 'MT19937'), ('numpy.random._philox', 'Philox'),
             ('numpy.random._sfc64', 'SFC64')}

    #: the plant state's own classes: constructors without side effects (a file
    #: may call them with its own arguments - nothing else of the package, e.g.
    #: launch.Graph, which starts processes)
    OURS = {('lamost_mount.plant', 'MountPlant'), ('lamost_mount.friction', 'LuGreFriction'),
            ('lamost_mount.wind', 'WindTorque'), ('lamost_mount.encoder', 'Encoder'),
            ('lamost_mount.link', 'LossyLink'), ('collections', 'deque')}

    def find_class(self, module, name):
        if (module, name) in self.NUMPY or (module, name) in self.OURS:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f'checkpoint: refusing {module}.{name} (not a '
                                     'plant-state type; not a file the plant wrote?)')


def load_checkpoint(fh):
    """The state dict of a checkpoint file (CheckpointUnpickler)."""
    st = CheckpointUnpickler(fh).load()
    if not isinstance(st, dict) or 'k' not in st:
        raise pickle.UnpicklingError('checkpoint: not a plant state')
    return st


class PlantNode(Node):
    """The mount servo plant with its encoder."""

    def __init__(self, **kwargs):
        super().__init__('plant', **kwargs)
        self.params = ParamBinding(self, PLANT)
        sc = self.sc = self.params.scenario
        self.sclock = SampleClock(sc.rate_hz)
        self.plant = MountPlant.from_scenario(sc)
        self.encoder = Encoder(sc.position_noise, sc.velocity_noise,
                               make_rng(sc.seed, 'encoder'),
                               arcsec_to_rad(sc.encoder_resolution_arcsec))
        self.n_steps = int(round(sc.duration_s * sc.rate_hz))
        self.realtime = sc.mode == 'realtime'
        self.lead = 1 if sc.delay_compensation else 0     # command stamp = sample + lead
        self.k = 0
        self.started = False
        self.finished = False
        # command path: command_delay_steps + the injected extra delay in samples and
        # the injected losses (link.py, same seed as the offline simulator; in realtime
        # the delay is held on the clock instead); the drive holds the newest command
        # that arrived
        self.link = LossyLink.from_scenario(sc, 'command')
        self.n_delay = len(self.link.line)
        self.u_hold = 0.0                    # newest command that arrived
        self.u_next = 0.0                    # applied over [t_k, t_k+1) when known early
        self._delayed = HeldQueue(sc.command_extra_delay_s)   # realtime: (index, volts)
        self.stats = dict(commands=0, rejected_nonfinite=0, rejected_stale=0,
                          rejected_future=0, rejected_absurd=0, late_commands=0,
                          safe_state_entries=0, safe_state_exits=0, missed_commands=0,
                          resent=0, late_ticks=0, max_lateness_us=0.0, first_command_tick=-1)
        self._latest = None                  # realtime: (index, volts)
        self.safe_state = False              # realtime watchdog tripped
        self._published = -1                 # realtime: newest sample published
        self._pub_ns = {}                    # sample -> monotonic ns of its encoder publish
        # encoder publish -> command arrival, per sample: the last 100 000 (bounded)
        self._latency_us = deque(maxlen=100_000)
        self.hop = HopLatency()              # /mount/drive_voltage publish -> take
        self._answered = 0                   # realtime: samples answered (in order)
        self._wall_start = None
        self._wall_end = None
        self._last_progress = (0, time.monotonic())

        self.k0 = 0                          # first sample of this process (resume)
        self.resumed_from = None
        self._history = None                 # resume: {sample: volts} of the controller
        if sc.checkpoint_file and os.path.exists(sc.checkpoint_file):
            self._load_checkpoint(sc.checkpoint_file)

        self.pub_enc = self.create_publisher(JointState, TOPICS['encoder'], PUB_QOS)
        self.pub_app = self.create_publisher(Vector3Stamped, TOPICS['applied_voltage'],
                                             PUB_QOS)
        self.pub_truth = self.create_publisher(JointTrajectory, TOPICS['truth'], PUB_QOS)
        self.pub_clock = self.create_publisher(ClockMsg, TOPICS['clock'], CLOCK_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, TOPICS['diagnostics'],
                                              DIAG_QOS)
        self.create_subscription(Vector3Stamped, TOPICS['drive_voltage'], self._on_command,
                                 sub_qos(self.sc))
        if self.resumed_from is not None:
            self._history = {}
            self._history_mark = (0, time.monotonic())
            self._history_sub = self.create_subscription(
                Vector3Stamped, TOPICS['drive_voltage'], self._on_history, RECORD_QOS)
        # reusable messages (rclpy serialises on publish)
        self._m_enc = JointState(name=[JOINT])
        self._m_truth = trajectory_msg()
        self._m_app = Vector3Stamped()
        self._m_clock = ClockMsg()
        for m in (self._m_enc, self._m_app):
            m.header.frame_id = JOINT

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self._start_timer = self.create_timer(0.02, self._try_start, clock=steady)
        if not self.realtime:
            self.create_timer(WATCHDOG_S, self._watchdog, clock=steady)
        self._thread = None
        self._stop = threading.Event()
        self.origin_ns = None                # realtime: sample k is due at origin + k ts

    # ------------------------------------------------------------------ start-up
    def _try_start(self):
        if self.started:
            return
        # an observer listens and a controller can answer; a sample lost while
        # the rest of the graph matches is re-sent by the watchdog
        graph = (self.pub_enc.get_subscription_count(),
                 self.count_publishers(TOPICS['drive_voltage']))
        if graph[0] < 1 or graph[1] < 1:
            self._graph_mark = None
            return
        # the same graph for START_SETTLE_S: discovery is two-sided, a reader that this
        # writer already counts may not yet take its first samples (seen: an observer
        # beside hosm_levant missing the first ~20 samples)
        now = time.monotonic()
        if getattr(self, '_graph_mark', None) is None or self._graph_mark[0] != graph:
            self._graph_mark = (graph, now)
            return
        if now - self._graph_mark[1] < START_SETTLE_S:
            return
        if self._history is not None and not self._history_complete():
            return
        self.started = True
        self._start_timer.cancel()
        self._wall_start = time.monotonic()
        self.get_logger().info(f'starting {self.sc.mode} run: {self.n_steps} samples at '
                               f'{self.sc.rate_hz:g} Hz')
        applied_prev = self._replay() if self._history is not None else None
        if self.realtime:
            self._thread = threading.Thread(target=self._realtime_loop, daemon=True)
            self._thread.start()
        else:
            self._publish_sample(applied_prev)

    # ------------------------------------------------------------------ restart
    def _state(self):
        return dict(version=1, k=self.k, plant=self.plant, encoder=self.encoder,
                    link=self.link, u_hold=self.u_hold, u_next=self.u_next,
                    stats=self.stats, latest=self._latest, answered=self._answered)

    def _maybe_checkpoint(self):
        path = self.sc.checkpoint_file
        if path and self.k % self.sc.checkpoint_every == 0:
            tmp = f'{path}.tmp'
            with open(tmp, 'wb') as fh:
                pickle.dump(self._state(), fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, path)              # atomic: a reader sees a whole file

    def _load_checkpoint(self, path):
        with open(path, 'rb') as fh:
            st = load_checkpoint(fh)           # only our own types (see README, Security)
        self.k = self.k0 = self.resumed_from = st['k']
        self.plant, self.encoder, self.link = st['plant'], st['encoder'], st['link']
        self.u_hold, self.u_next = st['u_hold'], st['u_next']
        self.stats = st['stats']
        self._latest, self._answered = st['latest'], st['answered']
        self.stats['restarts'] = self.stats.get('restarts', 0) + 1

    def _on_history(self, msg):
        u = msg.vector.x
        if finite(u) and abs(u) <= self.sc.absurd_command_factor * self.sc.voltage_limit:
            self._history[self.sclock.index(msg.header.stamp) - self.lead] = u

    HISTORY_WAIT_S = 6.0        # a reliable writer's heartbeat (Fast DDS: 3 s) and more

    def _history_complete(self):
        """The controller's history arrived: it reaches the checkpoint's sample and no
        new sample came for 0.3 s; or nothing came for HISTORY_WAIT_S after matching
        (the transient-local history reaches a late reader after the writer's next
        heartbeat: sometimes at once, sometimes seconds later)."""
        now = time.monotonic()
        if self._history_sub.get_publisher_count() < 1:
            self._matched_at = None
            return False
        if getattr(self, '_matched_at', None) is None:
            self._matched_at = now
        n, t = self._history_mark
        if len(self._history) != n:
            self._history_mark = (len(self._history), now)
            return False
        if now - self._matched_at >= self.HISTORY_WAIT_S:
            return True
        reaches = any(j >= self.k - 1 for j in self._history)
        return reaches and now - t >= 0.3

    def _replay(self):
        """Step from the checkpoint through the commands the graph sent since."""
        hist, self._history = self._history, None
        self.destroy_subscription(self._history_sub)
        last = max((j for j in hist if j >= self.k), default=self.k - 1)
        first = self.k
        missing = 0
        while self.k <= last and self.k < self.n_steps - 1:
            j = self.k
            tr = self.plant.truth()
            self.encoder.measure(tr.theta, tr.omega)         # keep the noise stream
            # the dead process may not have published these: truth and applied voltage
            # again (same values; the encoder is not re-sent - the others have it)
            self._cache = (tr, None, None)
            self._send_truth(j)
            if (j - 1 if self.realtime else j) not in hist:
                missing += 1                 # that command is not in the history
            if self.realtime:
                if j - 1 in hist:
                    self._answer_rt(j - 1, hist[j - 1])
                u, _ = self._realtime_voltage(j)
                self._publish_applied(j, u)
                self.plant.step(u, self.sclock.ts)
                self.k += 1
                continue
            self._next_from_line(j)
            applied = self._apply_lockstep(hist.get(j))
            if applied is not None:
                self._publish_applied(j, applied)
        self._published = self.k - 1
        self.k0 = self.k
        self.stats['replay_missing'] = self.stats.get('replay_missing', 0) + missing
        self.get_logger().warn(f'resumed from the checkpoint at sample {first}, replayed '
                               f'{self.k - first} commands ({missing} not in the history: '
                               f'held the last one): continuing at sample {self.k}')
        return None                           # every replayed voltage is published

    # ------------------------------------------------------------------ publishing
    def _publish_sample(self, applied_prev=None):
        """Lockstep: publish sample k - the encoder first (the loop waits for it),
        then the applied voltage(s), /clock and the truth."""
        k = self.k
        tr = self.plant.truth()
        pos, vel = self.encoder.measure(tr.theta, tr.omega)
        self._cache = (tr, pos, vel)
        self._send_encoder(k)
        if applied_prev is not None:
            self._publish_applied(k - 1, applied_prev)
        self._next_from_line(k)
        self._publish_clock(k)
        self._send_truth(k)

    def _next_from_line(self, k):
        """Lockstep with a delayed command path: what arrives now is applied over
        [t_k, t_k+1) (known before the command answering k); publish it."""
        if self.n_delay > 0:
            v = self.link.line.popleft()
            if v is not None:
                self.u_hold = v
            self.u_next = self.plant.limit(self.u_hold, self.sclock.ts)
            self._publish_applied(k, self.u_next)

    def _publish_clock(self, k):
        if k % self.sc.clock_every == 0:
            self._m_clock.clock = self.sclock.to_msg(k, self._m_clock.clock)
            self.pub_clock.publish(self._m_clock)

    def _send_encoder(self, k):
        _, pos, vel = self._cache
        m = self._m_enc
        self.sclock.to_msg(k, m.header.stamp)
        m.position, m.velocity = [pos], [vel]
        self._pub_ns.setdefault(k, time.monotonic_ns())
        self.pub_enc.publish(m)

    def _note_latency(self, idx):
        t = self._pub_ns.pop(idx, None)
        if t is not None:
            self._latency_us.append((time.monotonic_ns() - t) / 1000.0)
        if len(self._pub_ns) > 2000:                 # samples never answered
            for key in sorted(self._pub_ns)[:1000]:
                del self._pub_ns[key]

    def _send_truth(self, k):
        tr = self._cache[0]
        t = self._m_truth
        self.sclock.to_msg(k, t.header.stamp)
        set_point(t, tr.theta, tr.omega, tr.accel, tr.disturbance)
        self.pub_truth.publish(t)

    def _publish_applied(self, k, u):
        m = self._m_app
        self.sclock.to_msg(k, m.header.stamp)
        m.vector.x = u
        self.pub_app.publish(m)

    # ------------------------------------------------------------------ commands
    def _on_command(self, msg, info):
        self.hop.add(info)
        u = msg.vector.x
        if not finite(u):
            self.stats['rejected_nonfinite'] += 1
            return
        if abs(u) > self.sc.absurd_command_factor * self.sc.voltage_limit:
            self.stats['rejected_absurd'] += 1
            return
        idx = self.sclock.index(msg.header.stamp) - self.lead     # sample it answers
        self.stats['commands'] += 1
        if self.realtime:
            latest = self._latest
            if idx > self._published:              # answers a sample not yet published
                self.stats['rejected_future'] += 1
                return
            if self.link.active:
                # injected faults, realtime: lose the message, or hold it for the delay
                if self.link.lost():
                    return
                if self._delayed.delay_ns > 0:
                    self._delayed.hold((idx, u))
                    return
            if latest is not None and idx <= latest[0]:
                self.stats['rejected_stale'] += 1
                return
            self._answer_rt(idx, u)
            return
        if self.finished or not self.started:
            return
        if idx != self.k:
            self.stats['rejected_future' if idx > self.k else 'rejected_stale'] += 1
            return
        self._note_latency(idx)
        applied_prev = self._apply_lockstep(u)
        if self.k >= self.n_steps:
            if applied_prev is not None:
                self._publish_applied(self.k - 1, applied_prev)
            self._finish()
            return
        self._publish_sample(applied_prev)

    def _apply_lockstep(self, u):
        """Lockstep: command u [V] (None: never came) answers sample k; step to k+1.

        Returns the voltage applied over [t_k, t_k+1) when it is known only now."""
        applied_prev = None
        if self.link.lost():                    # injected loss: never arrived
            u = None
        if self.n_delay > 0:
            self.link.line.append(u)
            u_apply = self.u_next
        else:
            if u is not None:
                self.u_hold = u
            u_apply = applied_prev = self.plant.limit(self.u_hold, self.sclock.ts)
        self.plant.step(u_apply, self.sclock.ts)
        self.k += 1
        self._maybe_checkpoint()
        return applied_prev

    def _watchdog(self):
        if not self.started or self.finished:
            return
        k, t = self._last_progress
        now = time.monotonic()
        if self.k != k:
            self._last_progress = (self.k, now)
        elif now - t >= WATCHDOG_S:
            self.stats['resent'] += 1
            if self.n_delay > 0:
                self._publish_applied(self.k, self.u_next)
            self._send_encoder(self.k)
            self._send_truth(self.k)
            self._last_progress = (self.k, now)

    # ------------------------------------------------------------------ realtime
    def _realtime_loop(self):
        try:
            self._realtime_ticks()
        except Exception:  # noqa: BLE001
            if self.context.ok():
                raise           # a real failure; at shutdown publishing just stops

    def _realtime_ticks(self):
        ts_ns = int(round(1e9 / self.sc.rate_hz))
        # absolute schedule: sample k is due at origin + k ts (monotonic clock, the
        # same for every process of the host; reported as schedule_origin_ns)
        self.origin_ns = time.monotonic_ns() + 10 * ts_ns - self.k0 * ts_ns
        while not self._stop.is_set() and self.k < self.n_steps:
            k = self.k
            deadline = self.origin_ns + k * ts_ns
            remaining = deadline - time.monotonic_ns()
            if remaining > 300_000:
                time.sleep((remaining - 200_000) / 1e9)
            while time.monotonic_ns() < deadline:
                pass
            lateness = time.monotonic_ns() - deadline
            if lateness > ts_ns // 2:
                self.stats['late_ticks'] += 1
            if lateness / 1000.0 > self.stats['max_lateness_us']:
                self.stats['max_lateness_us'] = lateness / 1000.0
            self._release_delayed()
            latest = self._latest
            if k > 0 and (latest is None or latest[0] < k - 1):
                self.stats['late_commands'] += 1
            if latest is not None and self.stats['first_command_tick'] < 0:
                self.stats['first_command_tick'] = k       # the drive has a command from here
            # watchdog: no valid command for command_timeout_periods -> safe state
            u, stale = self._realtime_voltage(k)
            if stale and latest is not None and not self.safe_state:
                self.stats['safe_state_entries'] += 1
                self.get_logger().warn(f'no command for {self.sc.command_timeout_periods} '
                                       'samples: safe state (0 V)')
            elif self.safe_state and not stale:
                self.stats['safe_state_exits'] += 1
            self.safe_state = stale and latest is not None
            # the applied voltage first: the observer's prediction needs it
            self._publish_applied(k, u)
            tr = self.plant.truth()
            pos, vel = self.encoder.measure(tr.theta, tr.omega)
            self._cache = (tr, pos, vel)
            self._send_encoder(k)
            self._published = k
            self._publish_clock(k)
            self._send_truth(k)
            self.plant.step(u, self.sclock.ts)
            self.k = k + 1
            self._maybe_checkpoint()
        if self.k >= self.n_steps:
            # a command can still be in flight for the last samples: give it 50 ms
            time.sleep(0.05)
            self._finish()

    def _realtime_voltage(self, k):
        """(voltage over [t_k, t_k+1), stale): the newest command, or 0 V when there
        was none for command_timeout_periods samples (the safe state; with a
        slew-rate limit the drive ramps down to it)."""
        latest = self._latest
        stale = latest is None or k - 1 - latest[0] >= self.sc.command_timeout_periods
        return self.plant.limit(0.0 if stale else latest[1], self.sclock.ts), stale

    def _release_delayed(self):
        """Realtime: commands held for the injected delay arrive now."""
        for idx, u in self._delayed.due():
            latest = self._latest
            if latest is not None and idx <= latest[0]:
                self.stats['rejected_stale'] += 1
                continue
            self._answer_rt(idx, u)

    def _answer_rt(self, idx, u):
        if idx < self.n_steps - 1:
            self._answered += 1              # indices only increase: each one once
        self._latest = (idx, u)
        self._note_latency(idx)

    # ------------------------------------------------------------------ end
    def _finish(self):
        self.finished = True
        self._wall_end = time.monotonic()
        self.stats['missed_commands'] = (self.n_steps - 1 - self._answered
                                         if self.realtime else 0)
        self.get_logger().info(f'finished {self.n_steps} samples: {self.stats}')
        self._publish_diagnostics()

    def achieved_rate(self):
        if self._wall_start is None:
            return 0.0
        end = self._wall_end if self._wall_end is not None else time.monotonic()
        return (self.k - self.k0) / max(end - self._wall_start, 1e-9)

    def _publish_diagnostics(self):
        values = dict(mode=self.sc.mode, sample=self.k, sim_time_s=self.k * self.sclock.ts,
                      started=self.started, finished=self.finished,
                      achieved_rate_hz=self.achieved_rate(), rate_hz=self.sc.rate_hz,
                      voltage_clamped=self.plant.clamped, safe_state=self.safe_state,
                      applied_voltage=self.plant.u,
                      wall_time_s=((self._wall_end or time.monotonic()) - self._wall_start)
                      if self._wall_start else 0.0)
        values.update(self.stats)
        values['injected_command_losses'] = self.link.dropped
        values['answered_commands'] = self._answered
        if self.origin_ns is not None and not self.finished:
            values['schedule_origin_ns'] = self.origin_ns
            # how far behind its schedule the plant is (the next sample's due time)
            due = self.origin_ns + self.k * self.sclock.stamp_ns(1)
            values['schedule_lag_s'] = max(0.0, (time.monotonic_ns() - due) / 1e9)
        if self._latency_us:
            lat = sorted(self._latency_us)
            values['loop_latency_median_us'] = lat[len(lat) // 2]
            values['loop_latency_p99_us'] = lat[min(len(lat) - 1, int(0.99 * len(lat)))]
            values['loop_latency_max_us'] = lat[-1]
        values.update(self.hop.summary('hop_command'))
        level = DiagnosticStatus.OK
        msg = 'finished' if self.finished else ('running' if self.started else
                                                 'waiting for observer and controller')
        if self.safe_state:
            level = DiagnosticStatus.ERROR
            msg += '; SAFE STATE: no valid command, drive at 0 V'
        elif (self.stats['rejected_nonfinite'] or self.stats['rejected_future']
                or self.stats['rejected_absurd']):
            level = DiagnosticStatus.WARN
            msg += '; invalid commands refused'
        publish_status(self.pub_diag, 'lamost_mount/plant', level, msg, values,
                       self.sclock.to_msg(self.k, Time()))

    def close(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)


def main(args=None):
    return run_node(PlantNode, args)


if __name__ == '__main__':
    raise SystemExit(main())

"""The drive path: the mount, its encoder and the command path into the motor.

One object per plant, run by the offline simulator (servo.py) and by the plant
node alike. Per sample k it gives the encoder sample (and the truth, for
scoring), takes the command that answers it and applies a voltage over
[t_k, t_k+1):

* ``lockstep`` (and the offline simulator): the command answering sample k (or
  none: lost, never sent) acts over [t_k+D, t_k+D+1), D = ``command_delay_steps``
  + the injected delay: the drive holds the newest command that arrived (zero-order
  hold), clamps and slew-limits it, and knows that voltage from now on (the
  observer's prediction uses it); then the plant steps to k+1;
* ``realtime``: commands arrive any time (:meth:`DrivePath.offer`); at each tick
  the drive applies the newest valid one that is due, or 0 V - its safe state -
  when there was none for ``command_timeout_periods`` samples
  (:meth:`DrivePath.tick`). A command is due at the tick of its stamp: the one
  answering sample j is stamped j + lead (``lead``: the delay compensation's D
  samples; at least the one sample a message takes), so with D = 2 a command that
  came within one period waits a tick - the voltage the observer predicted with -
  instead of acting early.

Every command is checked first: non-finite or absurd (beyond
``absurd_command_factor`` x ``voltage_limit``) ones are refused and counted,
the rest clamped to +-voltage_limit (MountPlant.limit). Counters are in
``stats`` (the plant node reports them on /diagnostics).
"""
from collections import deque, namedtuple
import math

from ..physics.encoder import Encoder
from ..physics.plant import MountPlant
from .link import HeldQueue, LossyLink

#: sample k as the encoder gives it (truth: the plant's state, for scoring only)
Sample = namedtuple('Sample', 'k truth position velocity')

STATS = ('commands', 'rejected_nonfinite', 'rejected_stale', 'rejected_future',
         'rejected_absurd', 'late_commands', 'safe_state_entries', 'safe_state_exits',
         'missed_commands', 'resent', 'replay_missing', 'restarts')


class DrivePath:
    """Plant + encoder + command link + hold + safe state of one scenario."""

    def __init__(self, sc, timing=None):
        self.sc = sc
        self.ts = sc.ts
        self.plant = MountPlant.from_scenario(sc)
        self.encoder = Encoder.from_scenario(sc)
        self.n_steps = sc.n_steps
        self.realtime = (timing or sc.mode) == 'realtime'
        self.k = 0
        # the command path: a command answering sample k acts over [t_k+D, t_k+D+1),
        # D = command_delay_steps + the injected delay in samples, and may be lost
        # (the injected losses); realtime holds a command for the injected delay on
        # the clock instead. planned: the voltages over [t_k, t_k+D) already known
        # (0 V before the start)
        self.link = LossyLink.from_scenario(sc, 'command')
        self.n_delay = len(self.link.line)
        self.u_hold = 0.0                    # newest command that arrived
        self.planned = deque([0.0] * self.n_delay)
        self.delayed = HeldQueue(sc.command_extra_delay_s)
        self.latest = None                   # realtime: (sample answered, volts) applied
        self.queue = deque()                 # realtime: taken commands not yet due
        self.newest = -1                     # realtime: newest sample a command answered
        self.due_lag = max(1, sc.lead)       # realtime: answering j, due at tick j + due_lag
        self.published = -1                  # realtime: newest sample out
        self.answered = 0                    # realtime: samples answered, in order
        self.safe_state = False
        self.first_command_tick = -1         # realtime: the drive has a command from here
        self.stats = dict.fromkeys(STATS, 0)
        self.absurd = sc.absurd_command_factor * sc.voltage_limit

    # ------------------------------------------------------------------ samples
    def measure(self):
        """The encoder sample k (draws the encoder noise: once per sample)."""
        tr = self.plant.truth()
        pos, vel = self.encoder.measure(tr.theta, tr.omega)
        return Sample(self.k, tr, pos, vel)

    @property
    def finished(self):
        return self.k >= self.n_steps

    def check(self, u):
        """None if command u [V] may reach the drive, else the stat that refuses it."""
        if not (isinstance(u, float) and math.isfinite(u)):
            return 'rejected_nonfinite'
        if abs(u) > self.absurd:
            return 'rejected_absurd'
        return None

    # ------------------------------------------------------------------ lockstep
    def known_voltages(self):
        """(sample j, volts) of every voltage over [t_j, t_j+1), j >= k, known before
        the command answering k: those of the command line."""
        return list(enumerate(self.planned, start=self.k))

    def next_voltage(self):
        """The voltage over [t_k, t_k+1) as far as it is known before the command
        answering k (the observer's one-step prediction needs it)."""
        return self.planned[0] if self.n_delay else self.plant.u

    def apply(self, u, sent=True):
        """The command u [V] answering sample k (None: none; ``sent``: it was sent,
        so the injected loss is drawn); step to k+1.

        Returns (j, volts): the voltage over [t_j, t_j+1) that became known now,
        j = k + D (the drive holds the newest command that arrived, then clamps and
        slew-limits it after the voltage before it)."""
        if sent and self.link.lost():
            u = None
        if u is not None:
            self.u_hold = u
        before = self.planned[-1] if self.n_delay else self.plant.u
        known = self.plant.limit_from(self.u_hold, before, self.ts)
        self.planned.append(known)
        self.plant.advance(self.planned.popleft(), self.ts)
        self.k += 1
        return self.k - 1 + self.n_delay, known

    # ------------------------------------------------------------------ realtime
    def offer(self, idx, u):
        """Realtime: a valid command answering sample idx arrived; returns the stat
        that refuses it (future, stale) or None. With injected faults it may be lost
        or held for the delay (released by :meth:`release_delayed`)."""
        if idx > self.published:
            return 'rejected_future'
        if self.link.active:
            if self.link.lost():
                return None
            if self.delayed.delay_ns > 0:
                self.delayed.hold((idx, u))
                return None
        return self._take(idx, u)

    def _take(self, idx, u):
        if idx <= self.newest:
            return 'rejected_stale'
        if idx < self.n_steps - 1:
            self.answered += 1               # indices only increase: each one once
        self.newest = idx
        self.queue.append((idx, u))
        return None

    def _due(self, k):
        """Tick k: the newest command due (answering k - due_lag or before) is the one
        applied from now on."""
        q = self.queue
        while q and q[0][0] <= k - self.due_lag:
            self.latest = q.popleft()

    def release_delayed(self):
        """Realtime: commands held for the injected delay arrive now."""
        for idx, u in self.delayed.due():
            verdict = self._take(idx, u)
            if verdict:
                self.stats[verdict] += 1

    def tick(self):
        """Realtime tick k: the voltage over [t_k, t_k+1), with the late-command and
        safe-state accounting. Returns (volts, entered_safe_state)."""
        k = self.k
        self.release_delayed()
        self._due(k)
        latest = self.latest
        if k >= self.due_lag and (latest is None or latest[0] < k - self.due_lag):
            self.stats['late_commands'] += 1     # the command due now had not come
        if latest is not None and self.first_command_tick < 0:
            self.first_command_tick = k
        u, stale = self.voltage()
        entered = stale and latest is not None and not self.safe_state
        if entered:
            self.stats['safe_state_entries'] += 1
        elif self.safe_state and not stale:
            self.stats['safe_state_exits'] += 1
        self.safe_state = stale and latest is not None
        return u, entered

    def voltage(self):
        """Realtime: (voltage over [t_k, t_k+1), stale) - the newest command, or 0 V
        when there was none for command_timeout_periods samples (with a slew-rate
        limit the drive ramps down to it)."""
        latest = self.latest
        stale = latest is None or \
            self.k - self.due_lag - latest[0] >= self.sc.command_timeout_periods
        return self.plant.limit(0.0 if stale else latest[1], self.ts), stale

    def advance(self, u):
        """Realtime: integrate over [t_k, t_k+1) with the voltage of the tick."""
        self.plant.advance(u, self.ts)
        self.k += 1

    def finish(self):
        """End of the run: the samples never answered (realtime)."""
        self.stats['missed_commands'] = (self.n_steps - 1 - self.answered
                                         if self.realtime else 0)

    # ------------------------------------------------------------------ restart
    STATE = ('k', 'plant', 'encoder', 'link', 'u_hold', 'planned', 'stats', 'latest',
             'queue', 'newest', 'answered', 'first_command_tick')

    def state(self):
        """Everything a resumed drive needs (checkpoint.py pickles it)."""
        return dict(version=3, **{name: getattr(self, name) for name in self.STATE})

    def restore(self, st):
        for name in self.STATE:
            setattr(self, name, st[name])
        self.stats['restarts'] += 1
        self.published = self.k - 1

    def replay(self, history):
        """Step from a restored state through the commands the graph sent since
        (history: {sample answered: volts}); yields (k, truth, applied volts or None)
        for every replayed sample. Lockstep replays exactly; realtime gives each
        sample the command that answered the one before (the transport delay)."""
        last = max((j for j in history if j >= self.k), default=self.k - 1)
        while self.k <= last and self.k < self.n_steps - 1:
            j = self.k
            s = self.measure()                  # keeps the noise stream in step
            wanted = j - 1 if self.realtime else j
            if wanted not in history:
                self.stats['replay_missing'] += 1
            if self.realtime:
                if j - 1 in history:
                    self._take(j - 1, history[j - 1])
                self.published = j
                self._due(j)
                u, _ = self.voltage()
                self.advance(u)
                yield j, s.truth, j, u
                continue
            yield (j, s.truth, *self.apply(history.get(j)))
        self.published = self.k - 1

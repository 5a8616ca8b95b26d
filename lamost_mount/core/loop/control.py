"""The control path: reference, control law, its state source, watch and degraded law.

One object per controller, run by the offline simulator (servo.py) and by the
controller node alike. It takes the observer's estimates, the encoder samples
and (``hosm_true_accel``) the truth in any order and answers each sample once
with a drive voltage:

* nominal: for the estimate of sample k (stamped t_k, or t_k+1 with delay
  compensation) u = law(k(t), estimate) with s = theta_hat - k(t),
  s' = omega_hat - k'(t), s'' = a_hat - k''(t) (state source: factory.py);
* degraded: while the observer's estimate is stale (supervisor.ObserverWatch)
  each encoder sample is answered by the degraded law on the encoder alone.
  Whether a degraded answer waits for the sample's estimate depends on the
  timing: offline (``sampled``) it always does - the estimate, or its absence,
  is known within the sample; in lockstep it does once a restarted observer's
  estimates come again (the observer sets the pace); in realtime it never does.

A repeated input for the sample last answered (the plant re-sent it) gives the
same command again; stale or out-of-order inputs are refused and counted.

An operated drive (``operations``): the reference is the drive's program
(core/operations/program.py; the controller node adds the plans it receives to
``program``), and at the first sample of a hold plan the law is reset - a fresh,
bumpless start from the axis' position. A HOSM law gets the slew feed-forward with
``hosm_feedforward`` (core/operations/feedforward.py).
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

from ..contracts import ControlLaw, Derivatives, ReferenceSource
from ..control.factory import make_controller, state_source
from ..control.reference import make_reference, reference_key
from ..control.supervisor import DegradedLaw, ObserverWatch
from ..estimation.levant import LevantDifferentiator
from ..operations.feedforward import with_feedforward
from ..operations.program import Program
from ..track.on_plan import StreamOnPlan
from ..units import arcsec_to_rad, rad_to_arcsec
from .inputs import EncoderCheck, finite


class Command(NamedTuple):
    """A drive command: stamped sample ``idx`` (the sample it acts from), volts, the
    reference (k, k', k'', k''') it aimed at, and whether the degraded law gave it."""

    idx: int
    volts: float
    ref: Derivatives
    degraded: bool


#: an encoder sample the degraded law holds for its estimate: (index, position, velocity)
Held = tuple[int, float, float]

KEEP = 50
STATS = ('commands', 'rejected_invalid', 'rejected_stale', 'duplicates', 'rejected_future',
         'rejected_absurd', 'degraded_commands')


class ControlPath:
    """Reference + law + state source + observer watch + degraded law."""

    def __init__(self, sc: Any, timing: str | None = None, controller: ControlLaw | None = None,
                 reference: ReferenceSource | None = None) -> None:
        self.timing = timing or sc.mode          # 'sampled', 'lockstep' or 'realtime'
        self.sc = sc
        self.ts = sc.ts
        self.law = controller if controller is not None else \
            with_feedforward(sc, make_controller(sc))
        self.law.reset()
        self.program: Program | None = None
        ref: ReferenceSource
        if isinstance(reference, StreamOnPlan):       # operated, following a client's stream
            self.program, ref = reference.program, reference
        elif sc.operations:
            self.program = reference if isinstance(reference, Program) else \
                Program(sc.axis, sc.rate_hz, arcsec_to_rad(sc.initial_position_arcsec))
            ref = self.program
        else:
            ref = reference if reference is not None else make_reference(sc)
        self.ref: ReferenceSource = ref
        self.source = state_source(sc)
        self.measured = sc.position_source == 'measured'
        self.levant = (LevantDifferentiator.from_scenario(sc) if self.source == 'levant'
                       else None)
        self.lead = sc.lead                      # command stamp = sample + lead
        self.watch = ObserverWatch(sc.observer_timeout_periods, sc.observer_recovery_periods,
                                   lockstep=self.timing == 'lockstep',
                                   ts=sc.ts if self.timing == 'realtime' else None)
        self.fallback = DegradedLaw(sc.degraded_law, sc)
        self.u_avg = 0.0                         # mean nominal command (bumpless take-over)
        self.avg_gain = DegradedLaw.average_gain(sc.ts)
        self.check = EncoderCheck(sc)
        self.states: dict[int, tuple[float, float, float]] = {}
        self.encs: dict[int, float] = {}
        self.truths: dict[int, float] = {}
        self.held: Held | None = None            # degraded: (idx, pos, vel) waiting
        self.last_idx: int | None = None         # newest command stamp answered
        self.cache: Command | None = None
        self.err_sum2, self.err_n = 0.0, 0
        self.stats = dict.fromkeys(STATS, 0)
        self.stats.update(last_degraded_sample=-1, recovered_at_sample=-1)

    def retune(self, sc: Any) -> None:
        """Parameters that may change while running (gains, law, reference)."""
        self.law = with_feedforward(sc, make_controller(sc))
        if self.program is None and reference_key(sc) != reference_key(self.sc):
            self.ref = make_reference(sc)
        self.sc = sc

    @property
    def uses_observer(self) -> bool:
        return self.source != 'levant'

    def tracking_error_rms_arcsec(self) -> float:
        """RMS of theta_hat - k over the answered samples after settle_s."""
        return rad_to_arcsec(math.sqrt(self.err_sum2 / self.err_n)) if self.err_n else 0.0

    # ------------------------------------------------------------------ inputs
    def encoder(self, idx: int, pos: float, vel: float,
                now: float | None = None) -> list[Command]:
        """Encoder sample idx (at ``now``, monotonic s; None: no wall-clock rule)."""
        if not finite(pos, vel):
            self.stats['rejected_invalid'] += 1
            return []
        cmd = idx + self.lead                     # stamp of a command answering it
        if self.last_idx is not None and cmd < self.last_idx:
            self.stats['rejected_stale'] += 1
            return []
        if not self.check.accept(idx, pos, vel):
            self.stats['rejected_absurd'] += 1
            return []
        if self.watch.last_encoder is None or idx > self.watch.last_encoder:
            self.fallback.observe(self.ref.derivatives(idx * self.ts), pos, vel)
        if not self.uses_observer:
            self.watch.last_encoder = max(idx, self.watch.last_encoder or idx)
        elif self._degraded_at(idx, now):
            return self._degraded_encoder(idx, cmd, pos, vel)
        if self.measured or self.levant is not None:
            return self._store(self.encs, idx, pos)
        return []

    def _degraded_at(self, idx: int, now: float | None) -> bool:
        was = self.watch.degraded
        degraded = self.watch.note_encoder(idx, now)
        if degraded and not was:
            self.held = None
        return degraded

    def _degraded_encoder(self, idx: int, cmd: int, pos: float, vel: float) -> list[Command]:
        if cmd == self.last_idx:
            return self._repeat()
        if self._waits_for_estimate(idx):
            self.held = (idx, pos, vel)
            return []
        return [self._degraded_answer(idx, pos, vel)]

    def _waits_for_estimate(self, idx: int) -> bool:
        if self.timing == 'sampled':
            return True
        return self.watch.wait_for_estimate(idx)

    def estimate(self, idx: int, pos: float, vel: float, acc: float, age: int | None = None,
                 now: float | None = None) -> list[Command]:
        """The observer's estimate stamped idx (position, velocity, acceleration);
        ``age``: its age in samples (estimation.py)."""
        est = (pos, vel, acc)
        if not finite(*est):
            self.stats['rejected_invalid'] += 1
            return []
        newest = self.watch.last_encoder
        if newest is not None and idx > newest + 2 + self.lead:
            self.stats['rejected_future'] += 1        # no such encoder sample yet
            return []
        k = idx - self.lead                           # the encoder sample it derives from
        if not self.watch.degraded:
            self.watch.note_state(k, now)
            return self._store(self.states, idx, est)
        recovered = self.watch.note_state(k, now, age=age)
        held = self.held
        if not recovered:
            if held is not None and held[0] == k:
                return [self._degraded_answer(*held)]  # it waited for this one
            return []
        return self._recover(k, idx, held, est)

    def _recover(self, k: int, idx: int, held: Held | None,
                 est: tuple[float, float, float]) -> list[Command]:
        """The nominal law answers from here: a sample waiting for its estimate goes
        to it (this estimate, or a later one it now waits for)."""
        self.fallback.release()
        self.held = None
        self.stats['recovered_at_sample'] = k
        out = []
        if held is not None and self.measured:
            out += self._store(self.encs, held[0], held[1])
        if self.last_idx is None or idx > self.last_idx:
            out += self._store(self.states, idx, est)
        return out

    def no_estimate(self, idx: int) -> list[Command]:
        """Offline: the observer gives no estimate for sample idx (an outage)."""
        held = self.held
        if self.watch.degraded and held is not None and held[0] == idx:
            return [self._degraded_answer(*held)]
        return []

    def truth(self, idx: int, accel: float) -> list[Command]:
        """The plant's true acceleration at sample idx (``hosm_true_accel`` only)."""
        if not finite(accel):
            self.stats['rejected_invalid'] += 1
            return []
        return self._store(self.truths, idx, accel)

    # ------------------------------------------------------------------ control
    def _store(self, table: dict[int, Any], idx: int, value: Any) -> list[Command]:
        if self.last_idx is not None and idx < self.last_idx:
            self.stats['rejected_stale'] += 1
            return []
        if self.last_idx is not None and idx == self.last_idx:
            trigger = self.encs if self.levant is not None else self.states
            return self._repeat() if table is trigger else []
        table[idx] = value
        if len(table) > KEEP:
            del table[min(table)]
        return self._try(idx)

    def _repeat(self) -> list[Command]:
        if self.cache is None:
            return []
        self.stats['duplicates'] += 1
        return [self.cache]

    def _try(self, idx: int) -> list[Command]:
        ref = self.ref.derivatives(idx * self.ts)
        state = self._state(idx, ref)
        if state is None:
            return []
        if self.program is not None and self.program.restart(idx * self.ts):
            self.law.reset()
        u = self.law.compute(ref, *state)
        self.u_avg += self.avg_gain * (u - self.u_avg)
        return [self._answer(idx, u, ref, state[0], False)]

    def _state(self, idx: int, ref: Derivatives) -> tuple[float, float, float] | None:
        """(position, velocity, acceleration) for the law at sample idx, or None while
        an input is missing."""
        if self.levant is not None:
            if idx not in self.encs:
                return None
            z0, z1, z2 = self.levant.update(self.encs.pop(idx) - ref[0])
            return ref[0] + z0, ref[1] + z1, ref[2] + z2
        if idx not in self.states or (self.measured and idx not in self.encs) or \
                (self.source == 'truth' and idx not in self.truths):
            return None
        pos, vel, acc = self.states.pop(idx)
        if self.measured:
            pos = self.encs.pop(idx)
        if self.source == 'truth':
            acc = self.truths.pop(idx)
        return pos, vel, acc

    def _degraded_answer(self, idx: int, pos: float, vel: float) -> Command:
        """The degraded law's command for encoder sample idx."""
        self.held = None
        cmd = idx + self.lead
        ref = self.ref.derivatives(cmd * self.ts)
        u = self.fallback.compute(ref, pos, vel, self.u_avg)
        self.stats['degraded_commands'] += 1
        self.stats['last_degraded_sample'] = idx
        return self._answer(cmd, u, ref, pos, True)

    def _answer(self, idx: int, u: float, ref: Derivatives, pos: float,
                degraded: bool) -> Command:
        self.last_idx = idx
        for table in (self.states, self.encs, self.truths):
            for key in [j for j in table if j <= idx]:
                del table[key]
        self.stats['commands'] += 1
        if idx * self.ts >= self.sc.settle_s:
            self.err_sum2 += (pos - ref[0]) ** 2
            self.err_n += 1
        self.cache = Command(idx, u, ref, degraded)
        return self.cache

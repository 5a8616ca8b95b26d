"""The fast offline loop: servo.py's sampled loop as one compiled function.

For the scenarios most runs are - the HOSM controller on the adaptive observer,
a rigid plant, no injected faults - :class:`FastLoop` does what
:class:`~lamost_mount.core.loop.servo.ServoLoop` does sample by sample, in one
compiled call (core/jit.py) over the same kernels the path objects and the
nodes call: the plant's ``_rk4`` and ``_deriv``, the observer's ``_correct``,
``_predict`` and ``_forecast``, ``hosm_voltage``. The random streams are the
scenario's, drawn ahead in the order the path objects draw them, so the traces
are the sampled loop's bit for bit (test/unit/test_fast_loop.py).

What it does not cover (:func:`unsupported` names the reason) runs in the
sampled loop: another law or state source, a structural mode, injected link
faults, an observer outage, a controller object of the caller's. A reference other than a sine or a
ramp (a star track, a caller's object) is tabulated first: its derivatives at
every sample, from the same calls the control path makes.
A run that leaves the nominal path - an encoder sample or a sliding variable
the paths would refuse - is run again by the sampled loop, which then refuses
it in its own way.
"""
import math

import numpy as np

from ..control.hosm import HOSMController, hosm_voltage
from ..control.reference import RampReference, SineReference, make_reference
from ..estimation.observer import AdaptiveObserver, _correct, _forecast, _predict, scratch
from ..jit import njit
from ..physics.encoder import Encoder
from ..physics.plant import MountPlant, _deriv, _rk4
from ..streams import axis_rng
from ..units import arcsec_to_rad

#: the traces of a run (servo.simulate), one row each in the compiled loop
TRACE_FIELDS = ('t', 'theta', 'omega', 'accel', 'disturbance', 'friction', 'wind',
                'torque', 'pos_meas', 'vel_meas', 'pos_hat', 'vel_hat', 'acc_hat', 'd_hat',
                'ref', 'ref_vel', 'voltage')
N_TRACES = len(TRACE_FIELDS)
#: the plant's state vector: theta, omega, T, z, E_R, t, u (the voltage applied
#: last) and the count of clamped commands
S_T, S_U, S_CLAMPED = 5, 6, 7
REF_SINE, REF_RAMP, REF_TABLE = 0, 1, 2


def unsupported(sc, controller=None):
    """Why the fast loop cannot run this scenario, or None if it can."""
    checks = (
        (controller is not None, 'a controller object'),
        (sc.controller != 'hosm', f'controller {sc.controller!r}'),
        (sc.position_source != 'observer', f'position_source {sc.position_source!r}'),
        (sc.structural_mode_hz > 0, 'a structural mode'),
        (sc.command_drop_probability > 0 or sc.command_extra_delay_s > 0,
         'command link faults'),
        (sc.encoder_drop_probability > 0 or sc.encoder_extra_delay_s > 0,
         'encoder link faults'),
        (sc.observer_outage_s > 0, 'an observer outage'),
    )
    for refused, reason in checks:
        if refused:
            return reason
    return None


# ---------------------------------------------------------------------- kernels
@njit
def _reference(kind, R, idx, ts):
    """(k, k', k'') at sample idx: SineReference / RampReference.derivatives written
    out, or row idx of a table."""
    if kind == REF_SINE:
        A, B, w = R[0, 0], R[0, 1], R[0, 2]
        t = idx * ts
        s, c = math.sin(w * t), math.cos(w * t)
        return A * s + B, A * w * c, -A * w * w * s
    if kind == REF_RAMP:
        return R[0, 0] * (idx * ts) + R[0, 1], R[0, 0], 0.0
    return R[idx, 0], R[idx, 1], R[idx, 2]


@njit
def _encoder_ok(E, k, pos, vel, last):
    """EncoderCheck.accept (inputs.py) on sample k; last = (index, position)."""
    if not (math.isfinite(pos) and math.isfinite(vel)):
        return False
    if abs(pos) > E[3] or abs(vel) > E[4]:
        return False
    if last[0] >= 0 and k > last[0]:
        if abs(pos - last[1]) > E[4] * (k - int(last[0])) * E[5]:
            return False
    last[0], last[1] = k, pos
    return True


@njit
def _measure(E, noise, k, theta, omega):
    """Encoder.measure with the k-th pair of the encoder's normal draws."""
    pos = theta + E[0] * noise[2 * k]
    if E[2] > 0:
        pos = E[2] * np.rint(pos / E[2])
    return pos, omega + E[1] * noise[2 * k + 1]


@njit
def _wind(W, gusts, t):
    """WindTorque.torque(t) over the pre-drawn gusts; W = (enabled, constant, hold)."""
    if W[0] == 0.0:
        return 0.0
    return W[1] + gusts[int(math.floor(t / W[2] + 1e-9))]


@njit
def _drive(P, D, S, applied, k, u, rate, limit, ts, substeps, tw):
    """DrivePath.apply without a link: the command u answering sample k becomes the
    voltage over [t_k+D, t_k+D+1) (clamped, slew-limited), the plant steps."""
    before = applied[k + D - 1] if D else S[S_U]
    if u > limit or u < -limit:
        S[S_CLAMPED] += 1
        u = limit if u > 0 else -limit
    if rate > 0:
        du = rate * ts
        u = min(before + du, max(before - du, u))
    applied[k + D] = u
    v = applied[k]
    S[S_U] = v
    (S[0], S[1], S[2], S[3], S[4]) = _rk4(P, S[0], S[1], S[2], S[3], S[4], v, tw,
                                         ts / substeps, substeps)
    S[S_T] += ts


@njit
def _observe(OC, OM, ob, k, lead, applied, y, out, ahead, ws):
    """EstimationPath._estimate in sampled timing: predict (or start at the first
    sample), correct, and with delay compensation the prediction lead samples
    ahead (into ahead)."""
    x, xf, th, Xi, phi = ob
    C, W, K, IKC, F, G, H, FIKC = OM
    if k > 0:
        _predict(x, xf, th, Xi, phi, applied[k - 1], F, G, H, FIKC, ws)
    else:
        x[0], x[1], x[2] = y[0], (y[1] if y.shape[0] > 1 else 0.0), 0.0
    _correct(x, xf, th, Xi, phi, y, C, W, K, IKC, OC[0] != 0.0, OC[1], OC[2], OC[3], OC[4],
             OC[5], OC[6], int(OC[7]), OC[8], OC[9], out, ws)
    if lead:
        _forecast(xf, th, phi, applied[k:k + lead], F, G, H, OC[6], ahead, ws)
    else:
        ahead[:] = out


@njit
def _run(k0, k1, P, S, E, noise, last, W, gusts, OC, OM, ob, lead, D, applied, law, gains,
         ref_kind, R, ts, substeps, rate, limit, traces):
    """Samples k0 .. k1-1 of ServoLoop.step; returns the first sample the paths
    would refuse an input of, or -1."""
    out, ahead, y = np.empty(6), np.empty(6), np.empty(2)
    ws = scratch(OM[0].shape[0], ob[2].shape[0])
    for k in range(k0, k1):
        tw = _wind(W, gusts, S[S_T])
        tr = _deriv(P, S[0], S[1], S[2], S[3], S[S_U], tw, 0.0)
        pos, vel = _measure(E, noise, k, S[0], S[1])
        if not _encoder_ok(E, k, pos, vel, last):
            return k
        y[0], y[1] = pos, vel
        _observe(OC, OM, ob, k, lead, applied, y[:OM[0].shape[0]], out, ahead, ws)
        r0, r1, r2 = _reference(ref_kind, R, k + lead, ts)
        s, s1, s2 = ahead[0] - r0, ahead[1] - r1, ahead[2] - r2
        if not (math.isfinite(s) and math.isfinite(s1) and math.isfinite(s2)):
            return k
        u = hosm_voltage(law, gains, s, s1, s2)
        traces[0, k], traces[1, k], traces[2, k], traces[3, k] = S[S_T], S[0], S[1], tr[1]
        traces[4, k], traces[5, k], traces[6, k], traces[7, k] = tr[5], tr[6], tw, S[2]
        traces[8, k], traces[9, k] = pos, vel
        traces[10, k], traces[11, k], traces[12, k], traces[13, k] = \
            out[0], out[1], out[2], out[4]
        _drive(P, D, S, applied, k, u, rate, limit, ts, substeps, tw)
        if lead:
            r0, r1, _ = _reference(ref_kind, R, k, ts)
        traces[14, k], traces[15, k] = r0, r1
        traces[16, k] = S[S_U]
    return -1


# ---------------------------------------------------------------------- set-up
def _reference_table(ref, n, ts):
    """(kind, R) of a reference: its constants, or its derivatives at every sample."""
    if type(ref) is SineReference:
        return REF_SINE, np.array([[ref.A, ref.B, ref.w]])
    if type(ref) is RampReference:
        return REF_RAMP, np.array([[ref.r, ref.B, 0.0]])
    return REF_TABLE, np.array([ref.derivatives(j * ts)[:3] for j in range(n)], dtype=float)


def _observer(sc):
    """The observer's constants (OC, OM) and its state arrays, as AdaptiveObserver
    sets them up (the kernel starts the estimate at the first encoder sample)."""
    obs = AdaptiveObserver.from_scenario(sc)
    OC = np.array([obs.adaptation == 'nlms', obs.mu, obs.nu, obs.leak, obs.bound, obs.ts,
                  obs.a1, obs.REGRESSORS.index(obs.regressor), obs.v_scale, obs.paper_k],
                 dtype=float)
    OM = (obs.C, obs.W, obs.K, obs.IKC, obs.F, obs.G, obs.H, obs.FIKC)
    return obs, OC, OM


def _streams(sc, n):
    """The encoder's normal draws (two per sample) and the wind's gusts (one per
    hold interval), drawn ahead from the scenario's streams in the objects' order."""
    enc = Encoder.from_scenario(sc)
    noise = axis_rng(sc, 'encoder').standard_normal(2 * n)
    E = np.array([enc.sigma_p, enc.sigma_v, enc.resolution,
                  arcsec_to_rad(sc.encoder_position_limit_arcsec),
                  arcsec_to_rad(sc.encoder_speed_limit_arcsec_s), sc.ts])
    W = np.array([float(sc.wind_enabled), sc.wind_constant_torque, sc.wind_hold_s])
    intervals = int(math.floor((n + 1) * sc.ts / sc.wind_hold_s + 1e-9)) + 2
    gusts = (axis_rng(sc, 'wind').uniform(-sc.wind_gust_amplitude, sc.wind_gust_amplitude,
                                          intervals) if sc.wind_enabled else np.zeros(1))
    return noise, E, W, gusts


class FastLoop:
    """One scenario's run, in chunks of samples (:meth:`advance`)."""

    def __init__(self, sc, n, reference=None, reference_obj=None):
        self.sc, self.n = sc, n
        self.plant = MountPlant.from_scenario(sc)
        p = self.plant
        self.S = np.array([p.theta, p.omega, p.T, p.z, p.E_R, p.t, p.u, 0.0])
        self.noise, self.E, self.W, self.gusts = _streams(sc, n)
        self.last = np.array([-1.0, 0.0])
        self.obs, self.OC, self.OM = _observer(sc)
        self.lead, self.D = sc.lead, sc.command_delay_steps
        self.applied = np.zeros(n + self.D + self.lead + 1)
        ctrl = HOSMController.from_scenario(sc)
        self.law, self.gains = ctrl._law, ctrl.gains
        self.ref = (reference_obj if reference_obj is not None
                    else make_reference(sc, reference))
        self.ref_kind, self.R = _reference_table(self.ref, n + self.lead, sc.ts)
        self.traces = np.empty((N_TRACES, n))
        self.k = 0
        self.left_at = -1

    def advance(self, k1):
        """Run samples k .. k1-1; False if the run left the nominal path."""
        sc, o = self.sc, self.obs
        if o.x is None:                        # set at the first sample
            o.x = np.zeros(3)
        self.left_at = _run(self.k, k1, self.plant.P, self.S, self.E, self.noise, self.last,
                            self.W, self.gusts, self.OC, self.OM,
                            (o.x, o._xf, o.theta, o.Xi, o._phi), self.lead, self.D,
                            self.applied, self.law, self.gains, self.ref_kind, self.R, sc.ts,
                            self.plant.substeps, self.plant.rate_limit,
                            self.plant.voltage_limit, self.traces)
        self.k = k1
        return self.left_at < 0

    def results(self):
        """(traces dict, clamped count, max |theta_hat|, copper energy [J])."""
        tr = {f: self.traces[i].copy() for i, f in enumerate(TRACE_FIELDS)}
        return (tr, int(self.S[S_CLAMPED]), float(np.max(np.abs(self.obs.theta))),
                float(self.S[4]))

"""Baseline position controllers for comparison with the HOSM law (hosm.py).

Plain classes, no ROS. Every controller has an explicit sample period ``ts``
[s], ``compute(ref_derivs, position, velocity, acceleration) -> volts`` with
the signature of :meth:`lamost_mount.hosm.HOSMController.compute`
(ref_derivs = (k, k', k'', k''') in rad, rad/s, rad/s^2, rad/s^3, k''' may be
absent; position/velocity/acceleration are the estimates handed to the
controller, normally the adaptive observer's), saturation at the drive
limit, ``reset()`` and ``from_scenario(sc, **gains)``. Non-finite inputs are
refused with ValueError.

Linear model used for the design (plant.py, observer.py, L kept):

    theta/u = b / (s (s^2 + (R/L) s + c)),  b = Kt/(L J N) = 0.331,
    c = N Ke Kt/(L J N) = 33.1,  J = J_load/N^2 + J_motor = 30.2 kg m^2,

poles 0, -0.166, -199.8 rad/s: a double integrator with the armature pole
at 200 rad/s; 1 V gives 1.66e-3 rad/s^2 (5 N*m at the motor shaft); the
disturbance d ~ 5 +- 3 N*m (LuGre + wind, 10 ms steps) is ~1 V.

Tuning (default scenario, 1 kHz). Method: pole placement on the linear
model above ((s + 50)^4 for the PID loop, whose pole sum is fixed at
200 rad/s by the armature), then grid searches on the closed loop of
:func:`run_loop` (= sim.simulate: full plant, encoder noise, adaptive observer; 6 s sine,
seed 1, error RMS after 2 s; PID 54 points kd 3e4..1.6e6, SMC 18 points).
The simulated error keeps falling as the gains rise up to a crossover of
~400 rad/s, where the phase margin on the linear model is < 10 deg: that
optimum relies on the simulated plant equalling the design model. Two
presets therefore: ``tuning='robust'`` (default: best grid point with
PM >= 30 deg) and ``tuning='aggressive'`` (grid optimum). Figures from
:func:`loop_figures` (linear model, ideal estimates, ZOH as half a sample
of delay): crossover w_c of the loop broken at the plant input, phase
margin PM, -3 dB frequency w_T of theta/k with feed-forward off.
Errors: 20 s, seed 1, scored after 5 s (sine / slope, RMS, arcsec).

=================  ==========================================  ===============  ===============
controller         gains                                        w_c, PM, w_T     RMS sine/slope
=================  ==========================================  ===============  ===============
PIPCascade robust  kp=53 1/s, ki=840 1/s^2, kv=1e5 V s/rad,     140 r/s, 30 deg  0.0131/0.0120
                   |w_cmd| <= 0.43 rad/s                        142 r/s
PIPCascade aggr.   kv=6e5 V s/rad (kp, ki as robust)            425 r/s, 6 deg   0.0043/0.0044
PID robust         kp=5.3e6 V/rad, ki=8.4e7 V/(rad s),          140 r/s, 30 deg  0.0131/0.0120
                   kd=1e5 V s/rad, tau_d=0, feed-forward on     245 r/s
PID aggressive     kp=3.2e7, ki=5e8, kd=6e5                     425 r/s, 6 deg   0.0043/0.0044
SMC robust         lam=40 1/s, K=48 V, phi=4.8e-4 rad/s,        162 r/s, 35 deg  0.0124/0.0102
                   tau=2 ms (K/phi = 1e5 V s/rad)               40 r/s (= lam)
SMC aggressive     lam=80 1/s, phi=1.2e-4 rad/s                 364 r/s, 7 deg   0.0046/0.0045
HOSM + Levant      Eq. 12 a=24 V; L=12 rad/s^3 (grid 5..500)    --               0.0388/0.0376
HOSM + observer    default (sim.py)                             --               0.0039/0.0038
=================  ==========================================  ===============  ===============

PIPCascade with k' feed-forward and PID with derivative on the velocity
error are the same linear loop (kd = kv, kp_PID = kv kp, ki_PID = kv ki);
they differ only in the k'' feed-forward (negligible here), the velocity
command limit and the anti-windup, and measure the same.

:class:`LevantDifferentiator` is Levant's robust exact differentiator of
order 2 (discrete), to feed HOSM from the encoder alone; :func:`run_loop`
with ``state_source='levant'`` does that.
"""
import math

import numpy as np



def _check_finite(where, ref_derivs, position, velocity, acceleration):
    vals = [float(v) for v in ref_derivs] + [float(position), float(velocity),
                                             float(acceleration)]
    if len(ref_derivs) < 3 or not all(math.isfinite(v) for v in vals):
        raise ValueError(f'{where}: non-finite input (or fewer than 3 reference '
                         f'derivatives): refs={tuple(ref_derivs)!r}, '
                         f'state=({position!r}, {velocity!r}, {acceleration!r})')


def _positive(where, **kw):
    for name, val in kw.items():
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f'{where}: {name} must be finite and > 0, got {val!r}')


def _nonneg(where, **kw):
    for name, val in kw.items():
        if not (math.isfinite(val) and val >= 0):
            raise ValueError(f'{where}: {name} must be finite and >= 0, got {val!r}')


def _preset(cls, tuning):
    if tuning == 'robust':
        return cls.DEFAULT_GAINS
    if tuning == 'aggressive':
        return cls.AGGRESSIVE_GAINS
    raise ValueError(f"tuning must be 'robust' or 'aggressive', got {tuning!r}")


def _model_based(cls, sc, tuning, gains):
    """A model-based baseline of scenario sc: preset gains, overridden by ``gains``."""
    g = dict(_preset(cls, tuning))
    g.update(gains)
    return cls(sc.ts, voltage_limit=sc.voltage_limit, model=MotorModel.from_scenario(sc), **g)


def _sat(x, lim):
    """x limited to +-lim; NaN (overflowing inputs: inf - inf) gives 0, never NaN."""
    if x != x:
        return 0.0
    return lim if x > lim else (-lim if x < -lim else x)


class MotorModel:
    """Nominal mount model for feed-forward and design (motor shaft, SI)."""

    def __init__(self, J_eq, N, Kt, Ke, R, L):
        _positive('model', J_eq=J_eq, N=N, Kt=Kt, Ke=Ke, R=R, L=L)
        self.J_eq, self.N, self.Kt, self.Ke, self.R, self.L = (
            float(J_eq), float(N), float(Kt), float(Ke), float(R), float(L))
        self.JN = self.J_eq * self.N              # torque per load acceleration [N*m s^2]
        self.k_acc = self.R * self.JN / self.Kt   # V per rad/s^2 (steady armature)
        self.k_jerk = self.L * self.JN / self.Kt  # V per rad/s^3
        self.k_emf = self.N * self.Ke             # V per rad/s (back-EMF)

    @classmethod
    def from_scenario(cls, sc):
        return cls(sc.J_eq, sc.gear_ratio, sc.Kt, sc.Ke, sc.R, sc.L)

    def feedforward(self, k1, k2, k3=0.0):
        """Voltage that makes the nominal, undisturbed model follow k exactly."""
        return self.k_emf * k1 + self.k_acc * k2 + self.k_jerk * k3

    def plant_response(self, w):
        """theta/u at s = j w (array)."""
        s = 1j * np.asarray(w, dtype=float)
        b = self.Kt / (self.L * self.JN)
        c = self.N * self.Ke * self.Kt / (self.L * self.JN)
        return b / (s * (s * s + (self.R / self.L) * s + c))


# ----------------------------------------------------------------------
class PIPCascade:
    """Keck-style cascade: PI position loop -> velocity command -> P velocity loop.

        e      = k - theta_hat                                  [rad]
        w_cmd  = sat(k' + kp e + ki int e, velocity_limit)      [rad/s]
        u      = sat(kv (w_cmd - omega_hat), voltage_limit)     [V]

    omega_hat is the observer's filtered velocity (the ``velocity`` argument).
    Gains: kp [1/s], ki [1/s^2], kv [V*s/rad], velocity_limit [rad/s].
    Anti-windup: conditional integration -- the integrator is frozen while
    the voltage or the velocity command is saturated and the error would
    drive it further into saturation (``anti_windup=False`` disables it).

    Design: with k' fed forward this is the PID loop kd = kv, kp kv, ki kv
    (characteristic s^4 + 200 s^3 + (33 + 0.331 kv) s^2 + 0.331 kv kp s +
    0.331 kv ki), started from (s + 50)^4 and refined by the grid search
    (module docstring).
    """

    def __init__(self, ts, kp, ki, kv, voltage_limit, velocity_limit=math.inf,
                 anti_windup=True):
        _positive('pip', ts=ts, kp=kp, kv=kv, voltage_limit=voltage_limit)
        _nonneg('pip', ki=ki)
        if not velocity_limit > 0:
            raise ValueError('pip: velocity_limit must be > 0')
        self.ts, self.kp, self.ki, self.kv = float(ts), float(kp), float(ki), float(kv)
        self.limit = float(voltage_limit)
        self.velocity_limit = float(velocity_limit)
        self.anti_windup = bool(anti_windup)
        self.reset()

    DEFAULT_GAINS = dict(kp=53.0, ki=840.0, kv=1.0e5)
    AGGRESSIVE_GAINS = dict(kp=53.0, ki=840.0, kv=6.0e5)

    @classmethod
    def from_scenario(cls, sc, tuning='robust', **gains):
        g = dict(_preset(cls, tuning))
        g.setdefault('velocity_limit', 0.9 * sc.voltage_limit / (sc.gear_ratio * sc.Ke))
        g.update(gains)
        return cls(sc.ts, voltage_limit=sc.voltage_limit, **g)

    def reset(self):
        self.integral = 0.0                      # int e dt [rad*s]

    def compute(self, ref_derivs, position, velocity, acceleration):
        _check_finite('pip', ref_derivs, position, velocity, acceleration)
        e = ref_derivs[0] - position
        i_new = self.integral + self.ts * e
        w_raw = ref_derivs[1] + self.kp * e + self.ki * i_new
        w_cmd = _sat(w_raw, self.velocity_limit)
        u_raw = self.kv * (w_cmd - velocity)
        u = _sat(u_raw, self.limit)
        saturated = (w_cmd != w_raw) or (u != u_raw)
        if not (self.anti_windup and saturated and e * u_raw > 0):
            self.integral = i_new
        return u


class PID:
    """PID on the position error with reference feed-forward.

        e  = k - theta_hat                  [rad]
        ed = lowpass_tau_d(k' - omega_hat)   [rad/s]  (filtered velocity error)
        u  = sat(kp e + ki int e + kd ed + u_ff, voltage_limit)
        u_ff = N Ke k' + (R J N / Kt) k'' + (L J N / Kt) k'''   (if feedforward)

    Gains: kp [V/rad], ki [V/(rad*s)], kd [V*s/rad], tau_d [s] (first-order
    filter on the derivative, 0: none -- the observer's velocity is already
    filtered). u_ff is the nominal model inverse of the reference (the
    "acceleration feed-forward"). Anti-windup: conditional integration as in
    :class:`PIPCascade`.

    Design: s^4 + 200 s^3 + (33 + 0.331 kd) s^2 + 0.331 kp s + 0.331 ki; the
    sum of the poles is fixed at 200 rad/s by the armature, so (s + 50)^4 is
    the natural pole-placement start (kd = 4.5e4, kp = 1.5e6, ki = 1.9e7),
    refined by the grid search (module docstring).
    """

    DEFAULT_GAINS = dict(kp=5.3e6, ki=8.4e7, kd=1.0e5, tau_d=0.0)
    AGGRESSIVE_GAINS = dict(kp=3.2e7, ki=5.0e8, kd=6.0e5, tau_d=0.0)

    def __init__(self, ts, kp, ki, kd, voltage_limit, tau_d=0.0, model=None,
                 feedforward=True, anti_windup=True):
        _positive('pid', ts=ts, voltage_limit=voltage_limit)
        _nonneg('pid', kp=kp, ki=ki, kd=kd, tau_d=tau_d)
        if feedforward and model is None:
            raise ValueError('pid: feedforward needs a MotorModel')
        self.ts, self.kp, self.ki, self.kd = float(ts), float(kp), float(ki), float(kd)
        self.tau_d = float(tau_d)
        self.limit = float(voltage_limit)
        self.model = model
        self.feedforward = bool(feedforward)
        self.anti_windup = bool(anti_windup)
        # exact discretisation of the first-order derivative filter
        self._alpha = 1.0 if self.tau_d == 0 else 1.0 - math.exp(-self.ts / self.tau_d)
        self.reset()

    @classmethod
    def from_scenario(cls, sc, tuning='robust', **gains):
        return _model_based(cls, sc, tuning, gains)

    def reset(self):
        self.integral = 0.0
        self.ed = None

    def compute(self, ref_derivs, position, velocity, acceleration):
        _check_finite('pid', ref_derivs, position, velocity, acceleration)
        e = ref_derivs[0] - position
        ed_raw = ref_derivs[1] - velocity
        self.ed = ed_raw if self.ed is None else self.ed + self._alpha * (ed_raw - self.ed)
        u_ff = 0.0
        if self.feedforward:
            k3 = ref_derivs[3] if len(ref_derivs) > 3 else 0.0
            u_ff = self.model.feedforward(ref_derivs[1], ref_derivs[2], k3)
        i_new = self.integral + self.ts * e
        u_raw = self.kp * e + self.ki * i_new + self.kd * self.ed + u_ff
        u = _sat(u_raw, self.limit)
        if not (self.anti_windup and u != u_raw and e * u_raw > 0):
            self.integral = i_new
        return u


class BoundaryLayerSMC:
    """First-order sliding mode with a boundary layer.

        e = theta_hat - k,  e' = omega_hat - k',  s = e' + lam e   [rad/s]
        u = sat(u_eq - K sat(s / phi), voltage_limit)

    Equivalent control (``equivalent=True``), from the model of plant.py with
    the armature in steady state (T = (Kt/R)(u - N Ke omega)): s' = 0 needs
    J N theta'' = J N (k'' - lam e') and T = J N theta'' + d, so

        u_eq = (R/Kt) (J N (k'' - lam e') + d_hat) + N Ke omega_hat + (L J N/Kt) k'''

    d_hat = lowpass_tau(T_hat - J N a_hat): a_hat is the ``acceleration``
    argument, T_hat the controller's own model of the motor torque driven by
    its previous (saturated) commands (exact ZOH of T' = -(R/L)T + (Kt/L)(u -
    N Ke omega)). ``disturbance=False`` sets d_hat = 0.

    Gains: lam [1/s], K [V] (switching amplitude), phi [rad/s] (boundary layer
    width on s), tau [s] (d_hat filter). Inside the layer the loop is linear:
    with ideal estimates s' = -c s, c = Kt K / (R phi J N).
    """

    DEFAULT_GAINS = dict(lam=40.0, K=48.0, phi=4.8e-4, tau=0.002)
    AGGRESSIVE_GAINS = dict(lam=80.0, K=48.0, phi=1.2e-4, tau=0.002)

    def __init__(self, ts, lam, K, phi, voltage_limit, model, tau=0.002,
                 equivalent=True, disturbance=True):
        _positive('smc', ts=ts, lam=lam, K=K, phi=phi, voltage_limit=voltage_limit)
        _nonneg('smc', tau=tau)
        self.ts, self.lam, self.K, self.phi = float(ts), float(lam), float(K), float(phi)
        self.limit = float(voltage_limit)
        self.model = model
        self.tau = float(tau)
        self.equivalent = bool(equivalent)
        self.disturbance = bool(disturbance) and self.equivalent
        m = model
        self._fT = math.exp(-m.R / m.L * self.ts)
        self._gT = (1.0 - self._fT) * m.Kt / m.R
        self._alpha = 1.0 if self.tau == 0 else 1.0 - math.exp(-self.ts / self.tau)
        self.reset()

    @classmethod
    def from_scenario(cls, sc, tuning='robust', **gains):
        return _model_based(cls, sc, tuning, gains)

    def reset(self):
        self.T_hat = 0.0          # modelled motor torque at the current sample [N*m]
        self.d_hat = 0.0          # filtered disturbance estimate [N*m, motor shaft]
        self._u_prev = None
        self._w_prev = 0.0

    def compute(self, ref_derivs, position, velocity, acceleration):
        _check_finite('smc', ref_derivs, position, velocity, acceleration)
        m = self.model
        k, k1, k2 = ref_derivs[0], ref_derivs[1], ref_derivs[2]
        k3 = ref_derivs[3] if len(ref_derivs) > 3 else 0.0
        e, e1 = position - k, velocity - k1
        s = e1 + self.lam * e
        if self._u_prev is not None:     # torque model over [t_k-1, t_k)
            self.T_hat = self._fT * self.T_hat + self._gT * (
                self._u_prev - m.k_emf * self._w_prev)
        u_eq = 0.0
        if self.equivalent:
            if self.disturbance and self._u_prev is not None:
                d_raw = self.T_hat - m.JN * acceleration
                self.d_hat += self._alpha * (d_raw - self.d_hat)
            u_eq = ((m.R / m.Kt) * (m.JN * (k2 - self.lam * e1) + self.d_hat)
                    + m.k_emf * velocity + m.k_jerk * k3)
        u = _sat(u_eq - self.K * _sat(s / self.phi, 1.0), self.limit)
        self._u_prev, self._w_prev = u, velocity
        return u


# ----------------------------------------------------------------------
class LevantDifferentiator:
    """Levant's robust exact differentiator of order 2 (Levant 2003), discrete.

    For a signal f with |f'''| <= L [unit/s^3], sampled every ts:

        v0 = z1 - l0 L^(1/3) |z0 - f|^(2/3) sign(z0 - f)
        v1 = z2 - l1 L^(1/2) |z1 - v0|^(1/2) sign(z1 - v0)
        v2 =    - l2 L        sign(z2 - v1)
        z0 <- z0 + ts v0 + ts^2/2 z2,  z1 <- z1 + ts v1,  z2 <- z2 + ts v2

    (explicit Euler with the Taylor term of Livne & Levant 2014; l = (2, 1.5,
    1.1), Levant's values for n = 2). :meth:`update` takes f_k and returns
    (z0, z1, z2) after the step, i.e. the estimates of (f, f', f'') at
    t_k + ts; without noise the errors are O(L ts^3), O(L ts^2), O(L ts).
    The first sample initialises z0 = f, z1 = z2 = 0.
    """

    LAMBDAS = (2.0, 1.5, 1.1)

    def __init__(self, ts, lipschitz, lambdas=LAMBDAS):
        _positive('levant', ts=ts, lipschitz=lipschitz)
        if len(lambdas) != 3 or not all(l > 0 for l in lambdas):
            raise ValueError('levant: lambdas must be 3 positive numbers')
        self.ts, self.L = float(ts), float(lipschitz)
        self.l0, self.l1, self.l2 = (float(x) for x in lambdas)
        self._c0 = self.l0 * self.L ** (1.0 / 3.0)
        self._c1 = self.l1 * self.L ** 0.5
        self._c2 = self.l2 * self.L
        self.reset()

    @classmethod
    def from_scenario(cls, sc, lipschitz=None):
        return cls(sc.ts, cls.DEFAULT_LIPSCHITZ if lipschitz is None else lipschitz)

    DEFAULT_LIPSCHITZ = 12.0     # rad/s^3, grid {5..500} on the default scenario

    def reset(self):
        self.z = None

    def update(self, f):
        f = float(f)
        if not math.isfinite(f):
            raise ValueError(f'levant: non-finite sample {f!r}')
        if self.z is None:
            self.z = (f, 0.0, 0.0)
            return self.z
        z0, z1, z2 = self.z
        d0 = z0 - f
        v0 = z1 - self._c0 * abs(d0) ** (2.0 / 3.0) * math.copysign(1.0, d0) * (d0 != 0)
        d1 = z1 - v0
        v1 = z2 - self._c1 * math.sqrt(abs(d1)) * math.copysign(1.0, d1) * (d1 != 0)
        d2 = z2 - v1
        v2 = -self._c2 * (1.0 if d2 > 0 else (-1.0 if d2 < 0 else 0.0))
        ts = self.ts
        self.z = (z0 + ts * v0 + 0.5 * ts * ts * z2, z1 + ts * v1, z2 + ts * v2)
        return self.z


# ----------------------------------------------------------------------
def loop_figures(controller, model, w=None):
    """Linear-model figures of a controller (ideal estimates, continuous time).

    Returns dict(crossover_rad_s, phase_margin_deg, bandwidth_rad_s): the
    crossover of the loop gain broken at the plant input, its phase margin,
    and the -3 dB frequency of theta/k with the feed-forward off."""
    w = np.logspace(-1, 4, 20000) if w is None else np.asarray(w, dtype=float)
    s = 1j * w
    P = model.plant_response(w)
    if isinstance(controller, PID):
        c = controller
        D = c.kd * s / (1.0 + c.tau_d * s)
        Cfb = c.kp + c.ki / s + D          # u = Cfb (k - theta)
        Lg, Nref = Cfb * P, Cfb * P
    elif isinstance(controller, PIPCascade):
        c = controller
        Lg = c.kv * (c.kp + c.ki / s + s) * P
        Nref = c.kv * (c.kp + c.ki / s) * P
    elif isinstance(controller, BoundaryLayerSMC):
        c = controller
        g = c.K / c.phi
        fb = g * (s + c.lam)
        if c.equivalent:
            fb = fb + model.k_acc * c.lam * s - model.k_emf * s
        Lg, Nref = fb * P, g * c.lam * P
    else:
        raise TypeError(f'no linear model for {type(controller).__name__}')
    zoh = np.exp(-s * controller.ts / 2.0)     # hold: half a sample of delay
    Lg, Nref = Lg * zoh, Nref * zoh
    T = Nref / (1.0 + Lg)
    mag = np.abs(Lg)
    ic = int(np.argmax(mag < 1.0))
    pm = 180.0 + math.degrees(float(np.angle(Lg[ic])))
    pm = (pm + 180.0) % 360.0 - 180.0
    below = np.nonzero(np.abs(T) < 1.0 / math.sqrt(2.0))[0]
    bw = float(w[below[0]]) if below.size else float('inf')
    return {'crossover_rad_s': float(w[ic]), 'phase_margin_deg': pm,
            'bandwidth_rad_s': bw,
            'peak_closed_loop_db': float(20 * np.log10(np.max(np.abs(T))))}


def make_controller(sc):
    """The controller object a scenario selects (``controller`` parameter)."""
    from .hosm import HOSMController
    if sc.controller in ('hosm', 'hosm_true_accel', 'hosm_levant'):
        return HOSMController.from_scenario(sc)
    cls = {'pip': PIPCascade, 'pid': PID, 'smc': BoundaryLayerSMC}[sc.controller]
    return cls.from_scenario(sc, tuning=sc.baseline_tuning)


def run_loop(sc, controller, reference=None, duration=None, state_source='observer',
             settle=None, reference_obj=None):
    """sim.simulate with a given controller object; returns its metrics plus traces.

    ``state_source='levant'`` feeds the controller from a
    :class:`LevantDifferentiator` on s = y_pos - k(t_k) instead of the observer.
    Adds 'finite', and the traces 'error' [rad], 't' and 'voltage'."""
    from .sim import simulate
    if state_source not in ('observer', 'levant'):
        raise ValueError(f'unknown state_source {state_source!r}')
    over = {'controller': 'hosm_levant'} if state_source == 'levant' else {}
    if duration is not None:
        over['duration_s'] = float(duration)
    if settle is not None:
        over['settle_s'] = float(settle)
    m, tr = simulate(sc.replace(**over), reference=reference, controller=controller,
                     reference_obj=reference_obj)
    err = tr['theta'] - tr['ref']
    m.update(error=err, t=tr['t'], voltage=tr['voltage'],
             finite=bool(np.isfinite(err).all() and np.isfinite(tr['voltage']).all()))
    return m

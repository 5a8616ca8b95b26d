"""First-order sliding-mode position controller with a boundary layer (a baseline).

The comparison baseline of the first-order sliding-mode family; the paper's
third-order law is hosm.py. Interface of every controller: ``compute(ref_derivs,
position, velocity, acceleration) -> volts`` (see linear.py).
"""
import math

from ..checks import finite_control_inputs, nonnegative, positive, saturate
from .linear import model_based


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
        positive('smc', ts=ts, lam=lam, K=K, phi=phi, voltage_limit=voltage_limit)
        nonnegative('smc', tau=tau)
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
        return model_based(cls, sc, tuning, gains)

    def linear_loop(self, s, model):
        """(feedback, reference) transfer functions to the voltage inside the boundary
        layer (loop_figures)."""
        g = self.K / self.phi
        fb = g * (s + self.lam)
        if self.equivalent:
            fb = fb + model.k_acc * self.lam * s - model.k_emf * s
        return fb, g * self.lam

    def reset(self):
        self.T_hat = 0.0          # modelled motor torque at the current sample [N*m]
        self.d_hat = 0.0          # filtered disturbance estimate [N*m, motor shaft]
        self._u_prev = None
        self._w_prev = 0.0

    def compute(self, ref_derivs, position, velocity, acceleration):
        finite_control_inputs('smc', ref_derivs, position, velocity, acceleration)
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
        u = saturate(u_eq - self.K * saturate(s / self.phi, 1.0), self.limit)
        self._u_prev, self._w_prev = u, velocity
        return u

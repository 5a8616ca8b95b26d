"""Nonlinear adaptive observer (paper Eqs. 13-22, Marino & Tomei form), corrected.

Estimates the load position, velocity and acceleration and the total
disturbance d (motor shaft, N*m) from the encoder (position, optionally
velocity) and the applied drive voltage. Full derivation: ``doc/observer.md``.

Model (Eq. 4 with Eq. 13): x = [theta, omega, T],
    x' = A x + B_u u + B_d phi(t)^T vartheta,      y = C x
    A = [[0, 1, 0], [0, 0, a1], [0, a2, a3]],  B_u = [0, 0, g]^T,  B_d = [0, -a1, 0]^T
with a1 = 1/(J N), a2 = -N Ke Kt / L, a3 = -R/L, g = Kt/L, d = phi^T vartheta.

Discrete-time Marino-Tomei / Kreisselmeier observer (ZOH, exact discretisation
F = e^{A Ts}, G, H the ZOH integrals of B_u, B_d; K_f the filter gain):

    e_k        = y_k - C xhat_k                              (innovation)
    M_k        = C Xi_k                                      (p regressor columns)
    dtheta     = mu Gamma M^T W e / (nu + tr(W M Gamma M^T))  (NLMS; W = R^-1)
    theta_k+1  = Proj(theta_k + dtheta - leak Ts theta_k)
    xhat_k|k   = xhat_k + K_f e + (I - K_f C) Xi_k (theta_k+1 - theta_k)
    xhat_k+1   = F xhat_k|k + G u_k + H phi_k^T theta_k+1
    Xi_k+1     = F (I - K_f C) Xi_k + H phi_k^T              (3 x p filter)

Xi is the paper's xi (Eq. 17) with the right dimensions: 3 x p, driven by
(A - KC) as in Marino-Tomei. With vartheta constant the error
eps = (x - xhat) - Xi (vartheta - theta) obeys eps_k+1 = F (I - K_f C) eps_k
exactly, and y - C xhat = C eps + M (vartheta - theta): the adaptive law is
the gradient of that linear regression (the paper's Gamma xi_2 (y - c0 eta),
Eq. 20, with xi_2 replaced by C Xi).

Acceleration: theta'' = a1 (T - d), estimated as a1 (That_k|k - phi^T theta).
The paper's Eq. 22 adds an output-injection term (y - eta3_hat): that is the
derivative of the *estimated* velocity, which feeds the innovation (encoder
noise) straight into s'' of the HOSM law. It is left out (doc/observer.md).

Regressors phi: 'constant' [1]; 'scaled' (default) [1, omega_hat/v_scale] on
the observer's own filtered velocity (certainty equivalence, no raw-velocity
noise); 'paper' Eq. 13 [k, k x1, k x2, x1 x2, x1^2, x2^2] on *measured* states
in raw SI, with the paper's plain gradient law when adaptation='gradient'.
"""
from collections import namedtuple
import math

import numpy as np

Estimate = namedtuple('Estimate', 'position velocity acceleration torque disturbance '
                                  'innovation')


def expm(a):
    """Matrix exponential by scaling and squaring of a Taylor series (small a)."""
    a = np.asarray(a, dtype=float)
    norm = np.linalg.norm(a, 1)
    j = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.5 else 0
    a_s = a / (2.0 ** j)
    result = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for n in range(1, 30):
        term = term @ a_s / n
        result = result + term
        if np.linalg.norm(term, 1) < 1e-18 * np.linalg.norm(result, 1):
            break
    for _ in range(j):
        result = result @ result
    return result


def model_matrices(J_eq, N, Kt, Ke, R, L):
    """Continuous (A, B_u, B_d) of Eq. 4 in the states [theta, omega, T]."""
    a1 = 1.0 / (J_eq * N)
    a2 = -N * Ke * Kt / L
    a3 = -R / L
    g = Kt / L
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, a1], [0.0, a2, a3]])
    return A, np.array([0.0, 0.0, g]), np.array([0.0, -a1, 0.0])


def discretise(A, B_u, B_d, ts):
    """Exact ZOH discretisation: (F, G, H)."""
    n = A.shape[0]
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = A
    big[:n, n] = B_u
    big[:n, n + 1] = B_d
    e = expm(big * ts)
    return e[:n, :n], e[:n, n], e[:n, n + 1]


def kalman_gain(F, C, Q, R, iters=20000, tol=1e-13):
    """Steady-state filter gain K_f of x+ = F x + w, y = C x + v (iterated DARE)."""
    n = F.shape[0]
    P = np.eye(n)
    K = None
    for _ in range(iters):
        S = C @ P @ C.T + R
        K_new = P @ C.T @ np.linalg.inv(S)
        IKC = np.eye(n) - K_new @ C
        P_post = IKC @ P @ IKC.T + K_new @ R @ K_new.T      # Joseph form
        P_next = F @ P_post @ F.T + Q
        if K is not None and np.max(np.abs(K_new - K)) <= tol * (1 + np.max(np.abs(K))):
            return K_new
        K, P = K_new, 0.5 * (P_next + P_next.T)
    return K


class AdaptiveObserver:
    """Discrete Marino-Tomei adaptive observer of the mount (see module doc)."""

    def __init__(self, J_eq, N, Kt, Ke, R, L, ts, position_noise, velocity_noise,
                 regressor='scaled', adaptation='nlms', adaptation_rate=0.1,
                 regularisation=1.0, leakage=0.01, theta_bound=100.0,
                 velocity_scale=5e-5, process_noise=3.0, use_velocity=True,
                 paper_k=1.0):
        if regressor not in ('scaled', 'constant', 'paper'):
            raise ValueError(f'observer: unknown regressor {regressor!r}')
        if adaptation not in ('nlms', 'gradient'):
            raise ValueError(f'observer: unknown adaptation {adaptation!r}')
        if adaptation == 'nlms' and not (0 < adaptation_rate < 2):
            raise ValueError('observer: nlms adaptation_rate must be in (0, 2)')
        self.ts = float(ts)
        self.a1 = 1.0 / (J_eq * N)
        A, B_u, B_d = model_matrices(J_eq, N, Kt, Ke, R, L)
        self.F, self.G, self.H = discretise(A, B_u, B_d, self.ts)
        self.regressor = regressor
        self.adaptation = adaptation
        self.mu = float(adaptation_rate)
        self.nu = float(regularisation)
        self.leak = float(leakage) * self.ts
        self.bound = float(theta_bound)
        self.v_scale = float(velocity_scale)
        self.paper_k = float(paper_k)
        self.p = {'constant': 1, 'scaled': 2, 'paper': 6}[regressor]
        self.use_velocity = bool(use_velocity)
        # Output matrix and design noise (floored so a noise-free encoder still
        # gives a finite gain).
        sp = max(float(position_noise), 1e-12)
        sv = max(float(velocity_noise), math.sqrt(2.0) * sp / self.ts)
        if self.use_velocity:
            self.C = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
            self.W = np.diag([1.0 / sp ** 2, 1.0 / sv ** 2])
        else:
            self.C = np.array([[1.0, 0.0, 0.0]])
            self.W = np.array([[1.0 / sp ** 2]])
        self.K = self._design_gain(sp, sv, float(process_noise))
        self.IKC = np.eye(3) - self.K @ self.C
        self.FIKC = self.F @ self.IKC
        self.reset()

    def _design_gain(self, sp, sv, q):
        """Kalman filter gain for encoder noise (sp, sv) and torque noise q.

        Designed in coordinates scaled by the noise so the Riccati iteration
        is well conditioned (states span 1e-9 rad ... 10 N*m)."""
        D = np.diag([sp, sp / self.ts, 1.0])
        Di = np.linalg.inv(D)
        Fs = Di @ self.F @ D
        Hs = Di @ self.H
        E = np.diag([sp, sv][:self.C.shape[0]])
        Ei = np.linalg.inv(E)
        Cs = Ei @ self.C @ D
        Qs = np.outer(Hs, Hs) * q * q + 1e-12 * np.eye(3)
        Ks = kalman_gain(Fs, Cs, Qs, np.eye(self.C.shape[0]))
        return D @ Ks @ Ei

    def reset(self):
        self.x = None                           # predicted state xhat_k
        self.theta = np.zeros(self.p)           # parameter estimate
        self.Xi = np.zeros((3, self.p))         # filter of Eq. 17, 3 x p
        self._phi = np.zeros(self.p)
        self._xf = np.zeros(3)
        self._coasted = False

    def regressor_vector(self, y_pos, y_vel, v_hat):
        """phi_k of the configured disturbance model."""
        if self.regressor == 'constant':
            return np.array([1.0])
        if self.regressor == 'scaled':
            return np.array([1.0, v_hat / self.v_scale])
        k = self.paper_k
        return np.array([k, k * y_pos, k * y_vel, y_pos * y_vel, y_pos * y_pos,
                         y_vel * y_vel])

    def correct(self, y_pos, y_vel):
        """Measurement update at sample k; returns the filtered :class:`Estimate`."""
        if not (math.isfinite(y_pos) and math.isfinite(y_vel)):
            raise ValueError('observer: non-finite measurement')
        y = np.array([y_pos, y_vel][:self.C.shape[0]])
        if self.x is None:                      # first sample: start at the encoder
            self.x = np.array([y_pos, y_vel if self.use_velocity else 0.0, 0.0])
        e = y - self.C @ self.x
        M = self.C @ self.Xi
        theta_old = self.theta
        if self.adaptation == 'nlms':
            WM = self.W @ M
            denom = self.nu + float(np.sum(M * WM))
            step = self.mu * (WM.T @ e) / denom
        else:                                   # Eq. 20: dtheta/dt = Gamma (C xi)^T e
            step = self.ts * self.mu * (M.T @ e)
        theta = theta_old + step - self.leak * theta_old
        np.clip(theta, -self.bound, self.bound, out=theta)
        dtheta = theta - theta_old
        self.theta = theta
        xf = self.x + self.K @ e + self.IKC @ (self.Xi @ dtheta)
        self._xf = xf
        self._coasted = False
        self._phi = self.regressor_vector(y_pos, y_vel, xf[1])
        d_hat = float(self._phi @ theta)
        acc = float(self.a1 * (xf[2] - d_hat))
        return Estimate(float(xf[0]), float(xf[1]), acc, float(xf[2]), d_hat,
                        float(e[0]))

    def coast(self):
        """Sample k without a measurement (lost or late): no correction, no adaptation.

        The filtered state is the prediction (a Kalman filter's update with an
        infinite measurement variance); :meth:`predict` then propagates the
        filter Xi with F alone (no output injection happened). Before the first
        measurement it returns an all-zero estimate (nothing is known yet)."""
        if self.x is None:
            return Estimate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        xf = self._xf = self.x.copy()
        self._coasted = True
        self._phi = self.regressor_vector(xf[0], xf[1], xf[1])
        d_hat = float(self._phi @ self.theta)
        return Estimate(float(xf[0]), float(xf[1]), float(self.a1 * (xf[2] - d_hat)),
                        float(xf[2]), d_hat, 0.0)

    def forecast(self, voltages):
        """Estimate ``len(voltages)`` samples after the filtered one (state unchanged).

        For a measurement that arrives d samples late: the observer corrects
        with y_k-d and this propagates the model over the voltages applied over
        [t_k-d, t_k) (open loop, disturbance held at phi^T theta)."""
        if self.x is None:
            return Estimate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        d_hat = float(self._phi @ self.theta)
        xp = self._xf
        for u in voltages:
            xp = self.F @ xp + self.G * float(u) + self.H * d_hat
        return Estimate(float(xp[0]), float(xp[1]), float(self.a1 * (xp[2] - d_hat)),
                        float(xp[2]), d_hat, 0.0)

    def lookahead(self, u):
        """One-step prediction of the estimate at k+1 (state unchanged).

        u [V] is the voltage applied over [t_k, t_k+1); used for delay
        compensation when the command being computed acts one sample late."""
        d_hat = float(self._phi @ self.theta)
        xp = self.F @ self._xf + self.G * float(u) + self.H * d_hat
        return Estimate(float(xp[0]), float(xp[1]), float(self.a1 * (xp[2] - d_hat)),
                        float(xp[2]), d_hat, 0.0)

    def predict(self, u):
        """Time update with the voltage u [V] applied over [k, k+1)."""
        if self.x is None:
            return
        phi = self._phi
        self.x = self.F @ self._xf + self.G * float(u) + self.H * float(phi @ self.theta)
        self.Xi = (self.F if self._coasted else self.FIKC) @ self.Xi + np.outer(self.H, phi)

    @classmethod
    def from_scenario(cls, sc):
        return cls(sc.J_eq, sc.gear_ratio, sc.Kt, sc.Ke, sc.R, sc.L, sc.ts,
                   sc.position_noise, sc.velocity_noise, regressor=sc.regressor,
                   adaptation=sc.adaptation, adaptation_rate=sc.adaptation_rate,
                   regularisation=sc.adaptation_regularisation, leakage=sc.leakage,
                   theta_bound=sc.theta_bound, velocity_scale=sc.velocity_scale,
                   process_noise=sc.process_noise, use_velocity=sc.use_velocity)

"""Wind torque on the azimuth axis (paper Eqs. 1-2 and Sec. 5), load side.

Davenport's split: a constant part T_const = C_T*q*A*D with q = rho*V^2/2
(Eq. 1) and a time-varying part T_vary = rho*C_L*A*V*v(t) (Eq. 2). As in the
paper's simulation (Sec. 5), v(t) is represented by a uniform random torque in
+-T_gust redrawn every ``hold_s`` seconds and held in between, so

    T_wind(t) = T_const + U(-T_gust, T_gust) held over [n*hold, (n+1)*hold).

The helpers give T_const and T_gust from physical coefficients.
"""
import math


def davenport_constant_torque(C_T, rho, V, A, D):
    """Eq. 1: C_T * (rho V^2 / 2) * A * D [N*m]."""
    return C_T * 0.5 * rho * V * V * A * D


def gust_torque(rho, C_L, A, V, v_gust):
    """Eq. 2: rho * C_L * A * V * v(t) [N*m] for gust velocity v_gust [m/s]."""
    return rho * C_L * A * V * v_gust


class WindTorque:
    """Piecewise-constant random wind torque, reproducible from its generator."""

    def __init__(self, constant_torque, gust_amplitude, hold_s, rng, enabled=True):
        if hold_s <= 0:
            raise ValueError('wind hold_s must be > 0')
        self.constant = float(constant_torque)
        self.amplitude = float(gust_amplitude)
        self.hold_s = float(hold_s)
        self.enabled = bool(enabled)
        self._rng = rng
        self._index = -1
        self._gust = 0.0

    def torque(self, t):
        """Wind torque [N*m] at time t [s] (t must not decrease)."""
        if not self.enabled:
            return 0.0
        index = int(math.floor(t / self.hold_s + 1e-9))
        while self._index < index:      # one draw per interval: reproducible
            self._gust = float(self._rng.uniform(-self.amplitude, self.amplitude))
            self._index += 1
        return self.constant + self._gust


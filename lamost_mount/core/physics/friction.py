"""LuGre friction (paper Eq. 3; Canudas de Wit et al. 1995), load side.

    F      = sigma0*z + sigma1*dz/dt + sigma2*v
    dz/dt  = v - |v| * z / g(v)
    sigma0*g(v) = Fc + (Fs - Fc) * exp(-(v/vs)^2)        (Stribeck curve)

z is the bristle deflection [rad], v the load velocity [rad/s], F the friction
torque on the load [N*m]. In steady sliding (dz/dt = 0) z = g(v)*sign(v), so

    F_ss(v) = sigma2*v + (Fc + (Fs - Fc) exp(-(v/vs)^2)) * sign(v).
"""
import math

from ..jit import njit


@njit
def lugre(v, z, Fc, Fs, vs, sigma0, sigma1, sigma2):
    """Friction torque F [N*m] and dz/dt at velocity v and state z (compiled: the
    plant's right-hand side calls it 40 times per step)."""
    r = v / vs
    zd = v - abs(v) * sigma0 * z / (Fc + (Fs - Fc) * math.exp(-r * r))
    return sigma0 * z + sigma1 * zd + sigma2 * v, zd


class LuGreFriction:
    """LuGre model with explicit state derivative (integrated by the plant)."""

    def __init__(self, Fc, Fs, vs, sigma0, sigma1, sigma2):
        if not (vs > 0 and sigma0 > 0):
            raise ValueError('LuGre: stribeck velocity and sigma0 must be > 0')
        self.Fc, self.Fs, self.vs = float(Fc), float(Fs), float(vs)
        self.sigma0, self.sigma1, self.sigma2 = float(sigma0), float(sigma1), float(sigma2)

    def stribeck(self, v):
        """sigma0*g(v) [N*m]: the Stribeck curve."""
        r = v / self.vs
        return self.Fc + (self.Fs - self.Fc) * math.exp(-r * r)

    def z_dot(self, v, z):
        """Bristle state derivative dz/dt [rad/s]."""
        return self.torque(v, z)[1]

    def torque(self, v, z):
        """Friction torque F [N*m] and dz/dt at velocity v and state z."""
        return lugre(float(v), float(z), self.Fc, self.Fs, self.vs, self.sigma0, self.sigma1,
                     self.sigma2)

    def steady_state(self, v):
        """F_ss(v): friction in steady sliding at constant velocity v."""
        v = float(v)
        sgn = (v > 0) - (v < 0)
        return self.sigma2 * v + self.stribeck(v) * sgn

    def steady_state_z(self, v):
        """Bristle deflection in steady sliding, g(v)*sign(v)."""
        v = float(v)
        sgn = (v > 0) - (v < 0)
        return self.stribeck(v) / self.sigma0 * sgn

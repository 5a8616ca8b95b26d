"""Noisy encoder: measured position and velocity of the load axis.

position_m = Q(theta + n_p),  velocity_m = omega + n_v,  n_p ~ N(0, sigma_p^2),
n_v ~ N(0, sigma_v^2), Q an optional quantiser of step ``resolution`` [rad].
"""
import numpy as np

from ..jit import njit
from ..streams import axis_rng
from ..units import arcsec_to_rad


class Encoder:
    """White-noise (optionally quantised) position and velocity sensor."""

    def __init__(self, position_noise, velocity_noise, rng, resolution=0.0):
        if position_noise < 0 or velocity_noise < 0 or resolution < 0:
            raise ValueError('encoder noise and resolution must be >= 0')
        self.sigma_p = float(position_noise)
        self.sigma_v = float(velocity_noise)
        self.resolution = float(resolution)
        self._rng = rng

    @classmethod
    def from_scenario(cls, sc):
        """The encoder of a scenario, on its own 'encoder' random stream."""
        return cls(sc.position_noise, sc.velocity_noise, axis_rng(sc, 'encoder'),
                   arcsec_to_rad(sc.encoder_resolution_arcsec))

    def measure(self, theta, omega):
        """Return (position [rad], velocity [rad/s]) for true theta, omega."""
        n_p, n_v = self._rng.standard_normal(2)
        return reading(self.sigma_p, self.sigma_v, self.resolution, float(theta),
                       float(omega), float(n_p), float(n_v))


@njit
def reading(sigma_p, sigma_v, resolution, theta, omega, n_p, n_v):
    """(position, velocity) read for the truth and the standard normal draws n_p, n_v
    (quantised to ``resolution``, rounding half to even, if > 0)."""
    pos = theta + sigma_p * n_p
    if resolution > 0:
        pos = resolution * np.rint(pos / resolution)
    return pos, omega + sigma_v * n_v

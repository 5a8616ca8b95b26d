"""Checks of the samples a path takes in: what is refused never reaches the maths.

Shared by the estimation and the control path (both read the encoder).
"""
import math

from ..units import arcsec_to_rad


def finite(*values):
    """True if every value is a finite number."""
    try:
        return all(map(math.isfinite, values))
    except TypeError:
        return False


class EncoderCheck:
    """Refuses absurd encoder samples: a position beyond the travel limit, a velocity
    or a jump from the last accepted sample faster than the speed limit."""

    def __init__(self, sc):
        self.pos_limit = arcsec_to_rad(sc.encoder_position_limit_arcsec)
        self.speed_limit = arcsec_to_rad(sc.encoder_speed_limit_arcsec_s)
        self.ts = sc.ts
        self.last = None                 # (index, position) of the last accepted sample

    def accept(self, idx, pos, vel):
        """True (and remembered) if sample idx is plausible."""
        if abs(pos) > self.pos_limit or abs(vel) > self.speed_limit:
            return False
        if self.last is not None and idx > self.last[0]:
            j, p = self.last
            if abs(pos - p) > self.speed_limit * (idx - j) * self.ts:
                return False
        self.last = (idx, pos)
        return True

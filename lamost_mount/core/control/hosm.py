"""Third-order higher-order sliding-mode controller (paper Eq. 12; Levant 2003).

With s = theta - k(t) the tracking error has relative degree 3 in the drive
voltage u (Eqs. 5, 10): s''' = h(t, x) + b(t, x) u with 0 < Km <= b <= KM
(Eq. 11). Levant's nested law (Eq. 12) with the paper's coefficients 1 and 2:

    u = -a sign(s'' + beta2 (|s'|^3 + |s|^2)^(1/6) sign(s' + beta1 |s|^(2/3) sign(s)))

and Levant's (2005) quasi-continuous 3rd-order law, continuous away from
s = s' = s'' = 0:

    u = -a (s'' + 2 (|s'| + |s|^(2/3))^(-1/2) (s' + |s|^(2/3) sign s))
             / (|s''| + 2 (|s'| + |s|^(2/3))^(1/2))

s' and s'' come from the observer (filtered velocity, estimated acceleration),
never from the raw encoder velocity. The output is saturated at the drive limit.
"""
import math


def _sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def _root6(s, s1):
    """(|s'|^3 + |s|^2)^(1/6) without overflow for huge arguments."""
    try:
        return (abs(s1) ** 3 + s * s) ** (1.0 / 6.0)
    except OverflowError:
        return max(abs(s1) ** 0.5, abs(s) ** (1.0 / 3.0))   # the dominant term


def levant3(s, s1, s2, beta1=1.0, beta2=2.0):
    """Switching function of Eq. 12 (its sign is -u/a)."""
    inner = s1 + beta1 * abs(s) ** (2.0 / 3.0) * _sign(s)
    return s2 + beta2 * _root6(s, s1) * _sign(inner)


def levant3_control(s, s1, s2, a, beta1=1.0, beta2=2.0):
    """Eq. 12: u = -a sign(levant3(s, s', s''))."""
    return -a * _sign(levant3(s, s1, s2, beta1, beta2))


def quasi_continuous3_control(s, s1, s2, a):
    """Levant's quasi-continuous 3rd-order law (|u| <= a); 0 at the origin."""
    m = abs(s1) + abs(s) ** (2.0 / 3.0)
    if m == 0.0:
        return -a * _sign(s2)
    num = s2 + 2.0 * m ** -0.5 * (s1 + abs(s) ** (2.0 / 3.0) * _sign(s))
    den = abs(s2) + 2.0 * m ** 0.5
    u = -a * num / den
    if not math.isfinite(u):          # inf/inf for overflowing inputs: the sign is known
        u = -a * _sign(num)
    return max(-a, min(a, u))


class HOSMController:
    """Third-order sliding-mode position controller for the drive voltage."""

    def __init__(self, gain, voltage_limit, law='levant', beta1=1.0, beta2=2.0):
        if not (gain > 0 and voltage_limit > 0):
            raise ValueError('hosm: gain and voltage_limit must be > 0')
        if law not in ('levant', 'quasi_continuous'):
            raise ValueError(f"hosm: unknown law {law!r}")
        self.a, self.limit, self.law = float(gain), float(voltage_limit), law
        self.beta1, self.beta2 = float(beta1), float(beta2)

    @classmethod
    def from_scenario(cls, sc):
        return cls(sc.hosm_gain, sc.voltage_limit, sc.hosm_law, sc.hosm_beta1,
                   sc.hosm_beta2)

    def control(self, s, s1, s2):
        """Drive voltage [V] for sliding variable s [rad], s' [rad/s], s'' [rad/s^2]."""
        if not (math.isfinite(s) and math.isfinite(s1) and math.isfinite(s2)):
            raise ValueError('hosm: non-finite sliding variables')
        if self.law == 'levant':
            u = levant3_control(s, s1, s2, self.a, self.beta1, self.beta2)
        else:
            u = quasi_continuous3_control(s, s1, s2, self.a)
        return max(-self.limit, min(self.limit, u))

    def compute(self, ref_derivs, position, velocity, acceleration):
        """u from the reference (k, k', k'', ...) and the estimated state."""
        k, k1, k2 = ref_derivs[0], ref_derivs[1], ref_derivs[2]
        return self.control(position - k, velocity - k1, acceleration - k2)

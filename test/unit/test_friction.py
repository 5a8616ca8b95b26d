"""LuGre friction (Eq. 3): the steady-state curve, integrated, not assumed."""
import math

import pytest

from lamost_mount.core.physics.friction import LuGreFriction

PARAMS = dict(Fc=300.0, Fs=400.0, vs=2e-5, sigma0=3e8, sigma1=2e6, sigma2=1e5)


def expected(v, Fc=300.0, Fs=400.0, vs=2e-5, sigma2=1e5, **_):
    sgn = (v > 0) - (v < 0)
    return sigma2 * v + (Fc + (Fs - Fc) * math.exp(-(v / vs) ** 2)) * sgn


def integrate_z(fr, v, t_end):
    """RK4 on dz/dt at constant velocity v from z = 0."""
    z = 0.0
    rate = abs(v) * fr.sigma0 / fr.stribeck(v)      # 1/time constant
    h = min(0.05 / rate, t_end / 200)
    for _ in range(int(t_end / h)):
        k1 = fr.z_dot(v, z)
        k2 = fr.z_dot(v, z + 0.5 * h * k1)
        k3 = fr.z_dot(v, z + 0.5 * h * k2)
        k4 = fr.z_dot(v, z + h * k3)
        z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return z


@pytest.mark.parametrize('v', [-1e-3, -1e-4, -3e-5, -1e-5, -2e-6, 2e-6, 1e-5, 2e-5,
                               4e-5, 1e-4, 1e-3])
def test_steady_state_curve_from_integration(v):
    fr = LuGreFriction(**PARAMS)
    rate = abs(v) * fr.sigma0 / fr.stribeck(v)
    z = integrate_z(fr, v, 30.0 / rate)             # 30 time constants
    F, zd = fr.torque(v, z)
    assert abs(zd) < 1e-9 * abs(v)
    assert F == pytest.approx(expected(v, **PARAMS), rel=1e-7)
    assert fr.steady_state(v) == pytest.approx(expected(v, **PARAMS), rel=1e-12)


def test_stribeck_effect_and_presliding():
    fr = LuGreFriction(**PARAMS)
    # break-away (static) friction exceeds Coulomb friction at low speed
    assert fr.steady_state(1e-7) > fr.steady_state(1e-3) - PARAMS['sigma2'] * 1e-3
    assert fr.stribeck(0.0) == PARAMS['Fs']
    assert fr.stribeck(1.0) == pytest.approx(PARAMS['Fc'])
    # presliding: small displacement gives a spring torque sigma0 * z, not Coulomb
    assert fr.torque(0.0, 1e-7)[0] == pytest.approx(PARAMS['sigma0'] * 1e-7)


def test_rejects_bad_parameters():
    with pytest.raises(ValueError):
        LuGreFriction(300, 400, 0.0, 3e8, 2e6, 1e5)

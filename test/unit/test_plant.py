"""Mount plant (Eq. 4): energy balance, electrical steady state, limits, seeding."""
import math

import numpy as np
import pytest

from lamost_mount.core.physics.plant import MountPlant
from lamost_mount.core.config import Scenario
from lamost_mount.core.loop.servo import simulate


def bare_plant(**kw):
    args = dict(J_load=3e5, gear_ratio=100.0, J_motor=0.2, Kt=10.0, Ke=10.0, R=2.0,
                L=0.01, voltage_limit=48.0)
    args.update(kw)
    return MountPlant(**args)


@pytest.mark.parametrize('substeps', [10, 40])
def test_energy_conserved_with_resistive_loss(substeps):
    """Friction, wind, input off and Ke = Kt: kinetic + magnetic + int R i^2 dt const."""
    p = bare_plant(substeps=substeps)
    p.omega = 2e-3                      # load rad/s
    p.T = 30.0                          # N*m at the motor
    e0 = p.energy()
    for _ in range(3000):
        p.step(0.0, 1e-3)
    e1 = p.energy() + p.E_R
    assert p.E_R > 0.1 * e0             # the test exercises real dissipation
    assert e1 == pytest.approx(e0, rel=1e-9)


def test_energy_not_conserved_when_ke_differs():
    """The balance above is a real check: with Ke != Kt it breaks."""
    p = bare_plant(Ke=7.0)
    p.omega, p.T = 2e-3, 30.0
    e0 = p.energy()
    for _ in range(3000):
        p.step(0.0, 1e-3)
    assert abs(p.energy() + p.E_R - e0) > 1e-4 * e0


def test_no_load_speed_is_u_over_ke():
    p = bare_plant()
    for _ in range(15000):      # 25 mechanical time constants J R / (Ke Kt)
        p.step(12.0, 1e-3)
    assert p.N * p.omega == pytest.approx(12.0 / 10.0, rel=1e-6)   # motor rad/s
    assert abs(p.T) < 1e-6


def test_voltage_limit_and_nonfinite():
    p = bare_plant()
    assert p.step(1e6, 1e-3) == 48.0
    assert p.step(-100.0, 1e-3) == -48.0
    assert p.clamped == 2
    for bad in (float('nan'), float('inf'), -float('inf')):
        with pytest.raises(ValueError):
            p.step(bad, 1e-3)
    assert math.isfinite(p.theta) and math.isfinite(p.T)


def test_truth_disturbance_is_motor_shaft_referred():
    sc = Scenario(cogging_amplitude=0.0, wind_gust_amplitude=0.0)
    p = MountPlant.from_scenario(sc)
    p.omega = 1e-3                        # sliding, so friction ~ F_ss
    p.z = p.friction.steady_state_z(1e-3)
    tr = p.truth()
    F = p.friction.steady_state(1e-3)
    assert tr.disturbance == pytest.approx((F + 200.0) / 100.0, rel=1e-9)
    assert tr.accel == pytest.approx((0.0 - tr.disturbance) / (p.J_eq * p.N), rel=1e-9)


def test_same_seed_same_run_bit_for_bit():
    sc = Scenario(duration_s=1.0, settle_s=0.5)
    _, a = simulate(sc)
    _, b = simulate(sc)
    _, c = simulate(sc.replace(seed=7))
    for key in ('theta', 'wind', 'pos_meas', 'voltage'):
        assert np.array_equal(a[key], b[key])
    assert not np.array_equal(a['wind'], c['wind'])
    assert not np.array_equal(a['pos_meas'], c['pos_meas'])


def test_mismatch_factors_change_the_plant_not_the_model():
    from lamost_mount.core.estimation.observer import AdaptiveObserver
    sc = Scenario(mismatch_J=1.2, mismatch_Kt=0.9, mismatch_R=1.3)
    p = MountPlant.from_scenario(sc)
    assert p.J_eq == pytest.approx(1.2 * Scenario().J_eq)
    assert (p.Kt, p.Ke, p.R) == pytest.approx((9.0, 9.0, 2.6))
    nominal = AdaptiveObserver.from_scenario(Scenario())
    assert np.array_equal(AdaptiveObserver.from_scenario(sc).F, nominal.F)


def test_structural_mode_frequency_and_energy():
    """Two-mass mode: free motion at sqrt(k (1/J_s + 1/J_wheel)); energy conserved (zeta 0)."""
    p = bare_plant(mode_hz=10.0, mode_fraction=0.3, mode_damping=0.0, substeps=20)
    p.theta_s = 1e-6                         # structure deflected, all at rest
    def energy():
        rel = p.theta - p.theta_s
        return (p.energy() + 0.5 * p.J_s * p.omega_s ** 2 + 0.5 * p.k_s * rel ** 2)
    e0 = energy()
    rel = []
    for _ in range(2000):
        p.step(0.0, 1e-3)
        rel.append(p.theta - p.theta_s)
    assert energy() + p.E_R == pytest.approx(e0, rel=1e-7)
    rel = np.array(rel)
    crossings = np.flatnonzero(np.diff(np.sign(rel)) != 0)
    f = (len(crossings) - 1) / 2 / ((crossings[-1] - crossings[0]) * 1e-3)
    J_wheel = 0.7 * 3e5 + 0.2 * 100 ** 2
    expected = 10.0 * np.sqrt(1 + 0.3 * 3e5 / J_wheel)
    assert f == pytest.approx(expected, rel=0.02)


def test_structural_mode_off_is_the_rigid_plant():
    from lamost_mount.core.loop.servo import simulate
    a, _ = simulate(Scenario(duration_s=1.0, settle_s=0.5))
    b, _ = simulate(Scenario(duration_s=1.0, settle_s=0.5, structural_mode_hz=0.0,
                             structural_mode_fraction=0.5))
    assert a['position_error_rms_arcsec'] == b['position_error_rms_arcsec']


def test_slew_limit_is_what_step_applies_and_limit_changes_nothing():
    p = MountPlant.from_scenario(Scenario(voltage_rate_limit=10000.0))   # 10 V per ms
    assert p.limit(30.0, 1e-3) == 10.0 and p.u == 0.0                   # no state change
    assert p.step(30.0, 1e-3) == 10.0 and p.u == 10.0
    assert p.limit(-100.0, 1e-3) == 0.0                                 # clamp, then slew
    assert p.limit(1e6, 1e-3) == 20.0
    with pytest.raises(ValueError):
        p.limit(float('nan'), 1e-3)

"""Baseline controllers (lamost_mount/baselines.py): limits, tracking, differentiator,
anti-windup. Bounds are about 2x the values measured on 2026-12-15 (in comments)."""
import math

import numpy as np
import pytest

from lamost_mount.core.control import linear, smc
from lamost_mount.core.estimation.levant import LevantDifferentiator
from lamost_mount.core.loop.servo import run_loop
from lamost_mount.core.control.hosm import HOSMController
from lamost_mount.core.config import Scenario
from lamost_mount.core.units import arcsec_to_rad, rad_to_arcsec

SC = Scenario()
CLASSES = (linear.PIPCascade, linear.PID, smc.BoundaryLayerSMC)


@pytest.mark.parametrize('cls', CLASSES)
def test_saturates_at_drive_limit(cls):
    c = cls.from_scenario(SC)
    lim = SC.voltage_limit
    big = arcsec_to_rad(3600.0)
    assert c.compute((big, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0) == lim
    c.reset()
    assert c.compute((-big, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0) == -lim
    rng = np.random.default_rng(0)
    c.reset()
    for _ in range(500):
        r = rng.normal(0, 1e-4, 4)
        u = c.compute(tuple(r), *rng.normal(0, 1e-4, 3))
        assert math.isfinite(u) and abs(u) <= lim


@pytest.mark.parametrize('cls', CLASSES)
@pytest.mark.parametrize('bad', ['pos', 'vel', 'acc', 'ref', 'ref1'])
def test_refuses_non_finite(cls, bad):
    c = cls.from_scenario(SC)
    ref, x = [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    if bad == 'ref':
        ref[0] = math.nan
    elif bad == 'ref1':
        ref[1] = math.inf
    else:
        x[('pos', 'vel', 'acc').index(bad)] = math.nan
    with pytest.raises(ValueError):
        c.compute(tuple(ref), *x)


def test_bad_gains_refused():
    with pytest.raises(ValueError):
        linear.PID.from_scenario(SC, kp=-1.0)
    with pytest.raises(ValueError):
        smc.BoundaryLayerSMC.from_scenario(SC, phi=0.0)
    with pytest.raises(ValueError):
        linear.PIPCascade.from_scenario(SC, tuning='best')


# measured (6 s sine, seed 1, RMS after 2 s): PIP 0.0128", PID 0.0128", SMC 0.0121",
# HOSM + Levant (L = 12) 0.037"
@pytest.mark.parametrize('make,bound', [
    (lambda: linear.PIPCascade.from_scenario(SC), 0.025),
    (lambda: linear.PID.from_scenario(SC), 0.025),
    (lambda: smc.BoundaryLayerSMC.from_scenario(SC), 0.024),
], ids=['pip', 'pid', 'smc'])
def test_tracks_default_scenario(make, bound):
    r = run_loop(SC, make(), 'sine', duration=6.0, settle=2.0)
    assert r['finite']
    assert r['position_error_rms_arcsec'] < bound
    assert r['voltage_clamped'] == 0


def test_hosm_with_levant_differentiator_tracks():
    r = run_loop(SC, HOSMController.from_scenario(SC), 'sine', duration=6.0, settle=2.0,
                   state_source='levant')
    assert r['finite']
    assert r['position_error_rms_arcsec'] < 0.07


@pytest.mark.parametrize('kind', ['sine', 'cubic'])
def test_levant_differentiator_converges(kind):
    """No noise, L = 2 >= |f'''|, ts = 1 ms, from z = (f, 0, 0); errors for t >= 5 s.
    Measured max: 1.1e-8, 9.9e-6, 6.7e-3 (both signals)."""
    if kind == 'sine':
        def f(t):
            return math.sin(t) + 0.5, math.cos(t), -math.sin(t)
    else:                                              # f''' = 1
        def f(t):
            return 1 + 2 * t - 0.5 * t * t + t ** 3 / 6, 2 - t + t * t / 2, t - 1
    ts = 1e-3
    d = LevantDifferentiator(ts, 2.0)
    err = []
    for k in range(8000):
        z = d.update(f(k * ts)[0])                     # estimates for t_k + ts
        if (k + 1) * ts >= 5.0:
            err.append([abs(a - b) for a, b in zip(z, f((k + 1) * ts))])
    e = np.max(err, axis=0)
    assert e[0] < 2.5e-8 and e[1] < 2e-5 and e[2] < 1.3e-2
    with pytest.raises(ValueError):
        d.update(math.nan)


class _Step:
    def __init__(self, a):
        self.a = a

    def derivatives(self, t):
        return (self.a, 0.0, 0.0, 0.0)


def _overshoot(controller):
    r = run_loop(SC, controller, duration=2.0, settle=0.0,
                   reference_obj=_Step(arcsec_to_rad(1000.0)))
    assert r['finite']
    return rad_to_arcsec(float(np.max(r['error']))), r


def test_anti_windup_limits_overshoot_after_long_saturation():
    """1000" step: the drive is saturated for ~1.4 s. Measured overshoot: 362.7" with
    anti-windup, 361.7" with ki = 0 (the P-D part alone), 2113" without anti-windup."""
    with_aw, r = _overshoot(linear.PIPCascade.from_scenario(SC))
    no_int, _ = _overshoot(linear.PIPCascade.from_scenario(SC, ki=0.0))
    no_aw, _ = _overshoot(linear.PIPCascade.from_scenario(SC, anti_windup=False))
    assert np.count_nonzero(np.abs(r['voltage']) >= SC.voltage_limit) > 1000
    assert with_aw < no_int + 10.0                  # the integrator adds < 10"
    assert no_aw > 3.0 * with_aw                    # and the test can tell
    assert abs(rad_to_arcsec(r['error'][-1])) < 1.0  # settled at the end

"""Third-order HOSM (Eq. 12) and the quasi-continuous law."""
import numpy as np
import pytest

from lamost_mount.core.control.hosm import (HOSMController, levant3_control,
                               quasi_continuous3_control)


def eq12_numpy(s, s1, s2, a):
    """Independent transcription of Eq. 12 with numpy primitives."""
    inner = s1 + np.abs(s) ** (2 / 3) * np.sign(s)
    return -a * np.sign(s2 + 2 * (np.abs(s1) ** 3 + np.abs(s) ** 2) ** (1 / 6)
                        * np.sign(inner))


def test_matches_eq12_on_random_inputs():
    rng = np.random.default_rng(0)
    # span the scales met in use: s ~ 1e-9..1e-4 rad, s' ~ 1e-7..1e-3, s'' ~ 1e-5..1e-1
    s = rng.standard_normal(20000) * 10.0 ** rng.uniform(-9, -4, 20000)
    s1 = rng.standard_normal(20000) * 10.0 ** rng.uniform(-7, -3, 20000)
    s2 = rng.standard_normal(20000) * 10.0 ** rng.uniform(-5, -1, 20000)
    ours = np.array([levant3_control(a, b, c, 24.0) for a, b, c in zip(s, s1, s2)])
    ref = eq12_numpy(s, s1, s2, 24.0)
    assert np.array_equal(ours, ref)
    assert set(np.unique(ours)) == {-24.0, 24.0}


def test_quasi_continuous_bounded_and_signed():
    rng = np.random.default_rng(1)
    for _ in range(5000):
        s, s1, s2 = rng.standard_normal(3) * np.array([1e-7, 1e-5, 1e-3])
        u = quasi_continuous3_control(s, s1, s2, 24.0)
        assert abs(u) <= 24.0 + 1e-12
    # on the s'' axis it is -a sign(s'')
    assert quasi_continuous3_control(0.0, 0.0, 1e-3, 24.0) == -24.0
    assert quasi_continuous3_control(0.0, 0.0, 0.0, 24.0) == 0.0


@pytest.mark.parametrize('law', ['levant', 'quasi_continuous'])
def test_third_order_sliding_on_integrator_chain(law):
    """s''' = u + h, |h| << a: s reaches an O(a tau^3) vicinity of 0 and stays."""
    ctrl = HOSMController(10.0, 10.0, law=law)
    tau, sub = 1e-3, 20
    x = np.array([0.5, -0.2, 0.3])
    worst = 0.0
    for k in range(20000):
        u = ctrl.control(*x)
        h = 0.1 * np.sin(3 * k * tau)
        for _ in range(sub):
            x = x + (tau / sub) * np.array([x[1], x[2], u + h])
        if k * tau > 15.0:
            worst = max(worst, abs(x[0]))
    # measured: levant 10.5 a tau^3, quasi-continuous 1.3 a tau^3 (from |s0| = 0.5)
    assert worst < 30 * 10.0 * tau ** 3


def test_saturates_and_refuses_nonfinite():
    ctrl = HOSMController(24.0, 10.0)
    assert abs(ctrl.control(1.0, 1.0, 1.0)) == 10.0
    with pytest.raises(ValueError):
        ctrl.control(float('nan'), 0.0, 0.0)
    with pytest.raises(ValueError):
        HOSMController(24.0, 48.0, law='bang')

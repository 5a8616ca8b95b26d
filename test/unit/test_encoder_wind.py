"""Encoder noise and quantisation; wind hold, bounds and reproducibility."""
import numpy as np
import pytest

from lamost_mount.core.physics.encoder import Encoder
from lamost_mount.core.units import ARCSEC
from lamost_mount.core.physics.wind import WindTorque, davenport_constant_torque, gust_torque
from lamost_mount.core.streams import make_rng


def test_encoder_noise_levels_and_quantisation():
    enc = Encoder(0.001 * ARCSEC, 1.4 * ARCSEC, make_rng(3, 'encoder'))
    m = np.array([enc.measure(1e-4, 2e-5) for _ in range(20000)])
    assert np.std(m[:, 0]) == pytest.approx(0.001 * ARCSEC, rel=0.03)
    assert np.std(m[:, 1]) == pytest.approx(1.4 * ARCSEC, rel=0.03)
    assert np.mean(m[:, 0]) == pytest.approx(1e-4, abs=1e-10)
    q = Encoder(0.0, 0.0, make_rng(3, 'encoder'), resolution=0.01 * ARCSEC)
    pos, vel = q.measure(0.0123 * ARCSEC, 5.0)
    assert pos == pytest.approx(0.01 * ARCSEC) and vel == 5.0
    with pytest.raises(ValueError):
        Encoder(-1.0, 0.0, make_rng(3, 'encoder'))


def test_wind_is_held_bounded_and_reproducible():
    w = WindTorque(200.0, 300.0, 0.01, make_rng(5, 'wind'))
    t = np.arange(0, 2.0, 1e-3)
    x = np.array([w.torque(ti) for ti in t])
    assert np.all(np.abs(x - 200.0) <= 300.0)
    blocks = x.reshape(-1, 10)                    # 10 ms holds at 1 kHz
    assert np.all(blocks == blocks[:, :1])
    assert len(np.unique(blocks[:, 0])) == blocks.shape[0]
    assert abs(np.mean(x) - 200.0) < 30.0 and np.std(x) == pytest.approx(300 / 3 ** 0.5,
                                                                        rel=0.15)
    w2 = WindTorque(200.0, 300.0, 0.01, make_rng(5, 'wind'))
    assert np.array_equal(x, [w2.torque(ti) for ti in t])
    assert WindTorque(200.0, 300.0, 0.01, make_rng(5, 'wind'), enabled=False).torque(1) == 0


def test_davenport_formulas():
    # Eq. 1: C_T q A D, q = rho V^2 / 2; Eq. 2: rho C_L A V v
    assert davenport_constant_torque(0.5, 1.1, 10.0, 30.0, 2.0) == pytest.approx(
        0.5 * 0.5 * 1.1 * 100 * 30 * 2)
    assert gust_torque(1.1, 0.4, 30.0, 10.0, 2.0) == pytest.approx(1.1 * 0.4 * 30 * 10 * 2)

"""References (Sec. 5): values in arcsec and derivatives against finite differences."""
import pytest

from lamost_mount.core.control.reference import make_reference, RampReference, SineReference
from lamost_mount.core.config import Scenario
from lamost_mount.core.units import ARCSEC


def fd(f, t, h):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize('ref', [SineReference(10 * ARCSEC, 10 * ARCSEC, 1.0),
                                 SineReference(3e-4, -1e-5, 7.0),
                                 RampReference(ARCSEC, ARCSEC)])
@pytest.mark.parametrize('t', [0.0, 0.3, 2.0, 17.5])
def test_derivatives_match_finite_differences(ref, t):
    h = 1e-4
    d = ref.derivatives(t)
    for n in range(3):
        num = fd(lambda x: ref.derivatives(x)[n], t, h)
        scale = max(abs(d[n + 1]), abs(d[0]) * 1e-6, 1e-15)
        assert abs(num - d[n + 1]) <= 1e-6 * scale + 1e-14


def test_paper_references():
    sc = Scenario()
    sine = make_reference(sc, 'sine')
    assert sine.derivatives(0.0)[0] == pytest.approx(10 * ARCSEC)
    assert sine.derivatives(3.14159265358979 / 2)[0] == pytest.approx(20 * ARCSEC)
    slope = make_reference(sc, 'slope')
    assert slope.derivatives(4.0)[0] == pytest.approx(5 * ARCSEC)
    assert ARCSEC == pytest.approx(4.8481e-6, rel=1e-4)
    track = make_reference(sc, 'tracking')
    assert track.derivatives(1.0)[1] == pytest.approx(15.041 * ARCSEC)
    with pytest.raises(ValueError):
        make_reference(sc, 'square')

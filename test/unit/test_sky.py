"""Star tracks: the interpolation, astropy offline, the zenith pass, the refusals."""
import math
import subprocess
import sys

import numpy as np
import pytest

from lamost_mount.core.config import ConfigError, Scenario
from lamost_mount.core.sky.catalogue import STARS, parse_target
from lamost_mount.core.sky.track import StarTrack, sample_times

astropy = pytest.importorskip('astropy')

from lamost_mount.core.sky import astrometry  # noqa: E402
from lamost_mount.core.sky.reference import (  # noqa: E402
    culmination_rate, site_of, sky_of, target_of)

MAS = math.radians(1e-3 / 3600.0)


def test_quintic_polynomial_is_reproduced_with_its_derivatives():
    c = [0.3, -1.2, 0.5, 0.07, -0.01, 0.002]
    step = 0.7
    times, _ = sample_times(10.0, step)
    track = StarTrack(np.polyval(c[::-1], times), step)
    for t in (0.0, 0.33, 3.5, 7.0, 9.99):
        want = [np.polyval(np.polyder(c[::-1], n), t) for n in range(4)]
        want[0] -= c[0]                     # relative to the angle at t = 0
        got = track.derivatives(t)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-9), (t, got, want)


def test_position_velocity_and_acceleration_are_continuous_at_the_samples():
    times, _ = sample_times(20.0, 1.0)
    track = StarTrack(np.sin(0.3 * times) + 0.1 * times ** 2, 1.0)
    for knot in (1.0, 5.0, 13.0):
        left = track.derivatives(knot - 1e-9)
        right = track.derivatives(knot + 1e-9)
        assert np.allclose(left[:3], right[:3], atol=1e-7), (knot, left, right)


@pytest.mark.parametrize('target', ['Capella', 'Aldebaran', 'zenith_pass'])
def test_track_matches_astropy_at_random_instants_within_1_mas(target):
    sc = Scenario(reference='star', star_target=target, duration_s=60.0, settle_s=1.0)
    sky = sky_of(sc)
    site = site_of(sc)
    _, ra, dec = target_of(sc, site)
    when = np.random.default_rng(7).uniform(0.0, 60.0, 25)
    az, alt = astrometry.altaz(sc.star_start_utc, when, ra, dec, site)
    for axis, truth in (('azimuth', az), ('altitude', alt)):
        tr = getattr(sky, axis)
        got = np.array([tr.derivatives(t)[0] + tr.origin for t in when])
        diff = np.abs(np.angle(np.exp(1j * (got - truth))))
        assert diff.max() <= MAS, (axis, diff.max() / MAS)


def test_zenith_pass_peak_azimuth_rate_is_the_analytic_culmination_rate():
    sc = Scenario(reference='star', star_target='zenith_pass', duration_s=120.0, settle_s=1.0)
    sky = sky_of(sc)
    z = math.pi / 2 - sky.altitude_range[1]
    assert math.degrees(z) == pytest.approx(1.0, abs=0.01)
    want = culmination_rate(sky.dec_deg, z)
    assert sky.peak_rate['azimuth'] == pytest.approx(want, rel=0.01)
    # culmination mid-run: the altitude rate changes sign there
    assert sky.altitude.derivatives(50.0)[1] > 0 > sky.altitude.derivatives(70.0)[1]


def test_refraction_lifts_the_star():
    plain = sky_of(Scenario(reference='star', duration_s=2.0, settle_s=1.0))
    bent = sky_of(Scenario(reference='star', duration_s=2.0, settle_s=1.0,
                           star_refraction=True))
    lift = math.degrees(bent.altitude.origin - plain.altitude.origin) * 3600
    assert 5.0 < lift < 120.0, lift        # tens of arcsec at 40-70 deg altitude


NO_NETWORK = r'''
import socket
def refuse(*a, **k):
    raise OSError('network blocked by the test')
socket.socket.connect = refuse
socket.create_connection = refuse
socket.getaddrinfo = refuse
from lamost_mount.core.config import Scenario
from lamost_mount.core.sky.reference import sky_of
sky = sky_of(Scenario(reference='star', star_target='Vega', duration_s=5.0, settle_s=1.0,
                      star_start_utc='2027-06-01T16:00:00'))
print(sky.azimuth.origin)
'''


def test_astropy_never_touches_the_network():
    p = subprocess.run([sys.executable, '-c', NO_NETWORK], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert math.isfinite(float(p.stdout.split()[-1]))
    assert 'network blocked' not in p.stderr


def test_a_star_below_the_horizon_is_refused():
    sc = Scenario(reference='star', star_target='Sirius', star_start_utc='2026-12-16T04:00:00',
                  duration_s=2.0, settle_s=1.0)
    with pytest.raises(ConfigError, match="'star_target'.*below mount_min_altitude_deg"):
        sky_of(sc)


def test_a_track_beyond_the_rate_limit_is_refused():
    sc = Scenario(reference='star', star_target='zenith_pass', duration_s=20.0, settle_s=1.0,
                  mount_max_rate_deg_s=0.05)
    with pytest.raises(ConfigError, match="'mount_max_rate_deg_s' = 0.05: the azimuth"):
        sky_of(sc)
    with pytest.raises(ConfigError, match="'mount_max_accel_deg_s2'"):
        sky_of(sc.replace(mount_max_rate_deg_s=1.0, mount_max_accel_deg_s2=1e-9))


@pytest.mark.parametrize('key,value', [('star_target', 'Sun'), ('star_target', '400,10'),
                                       ('star_start_utc', 'tonight')])
def test_bad_star_parameters_are_refused_with_their_name(key, value):
    with pytest.raises(ConfigError, match=f"'{key}'"):
        Scenario(reference='star', **{key: value})


def test_catalogue_names_and_coordinates():
    assert len(STARS) >= 12
    assert parse_target('vega')[0] == 'Vega'
    assert parse_target('279.2,38.8')[1:] == (279.2, 38.8)
    for ra, dec in STARS.values():
        assert 0 <= ra < 360 and -90 <= dec <= 90


def test_offline_run_tracks_a_star():
    from lamost_mount.core.loop.servo import simulate
    sc = Scenario(reference='star', star_target='Capella', duration_s=3.0, settle_s=1.0)
    m, _ = simulate(sc)
    assert m['position_error_rms_arcsec'] < 0.05, m['position_error_rms_arcsec']

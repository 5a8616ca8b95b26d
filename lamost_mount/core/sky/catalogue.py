"""Observing sites and a dozen bright stars (ICRS, epoch J2000).

Sites: geodetic latitude and longitude [deg, east positive] and height [m].
Stars: right ascension and declination [deg], ICRS positions of the Hipparcos
catalogue as SIMBAD lists them, rounded to 0.1" (proper motion ignored: over
the years since J2000 the brightest move < 2", far below what a servo test
needs). ``zenith_pass`` is not a star: see :func:`zenith_pass`.
"""
import math

SITES = {
    # Xinglong Observing Station (NAOC), the site of LAMOST
    'xinglong': (40.3958, 117.5775, 960.0),
    # Lenghu, Saishiteng mountain (Deng et al., Nature 596, 353, 2021)
    'lenghu': (38.6068, 93.8961, 4200.0),
}


def _hms(h, m, s):
    return 15.0 * (h + m / 60.0 + s / 3600.0)


def _dms(d, m, s):
    return math.copysign(abs(d) + m / 60.0 + s / 3600.0, d if d != 0 else 1.0)


STARS = {
    'Sirius': (_hms(6, 45, 8.92), _dms(-16, 42, 58.0)),
    'Arcturus': (_hms(14, 15, 39.67), _dms(19, 10, 56.7)),
    'Vega': (_hms(18, 36, 56.34), _dms(38, 47, 1.3)),
    'Capella': (_hms(5, 16, 41.36), _dms(45, 59, 52.8)),
    'Rigel': (_hms(5, 14, 32.27), _dms(-8, 12, 5.9)),
    'Procyon': (_hms(7, 39, 18.12), _dms(5, 13, 30.0)),
    'Betelgeuse': (_hms(5, 55, 10.31), _dms(7, 24, 25.4)),
    'Altair': (_hms(19, 50, 47.00), _dms(8, 52, 6.0)),
    'Aldebaran': (_hms(4, 35, 55.24), _dms(16, 30, 33.5)),
    'Spica': (_hms(13, 25, 11.58), _dms(-11, 9, 40.8)),
    'Pollux': (_hms(7, 45, 18.95), _dms(28, 1, 34.3)),
    'Deneb': (_hms(20, 41, 25.92), _dms(45, 16, 49.2)),
    'Regulus': (_hms(10, 8, 22.31), _dms(11, 58, 2.0)),
    'Polaris': (_hms(2, 31, 49.09), _dms(89, 15, 50.8)),
}

#: the named stress case: a star culminating this far from the zenith
ZENITH_PASS_DISTANCE_DEG = 1.0


def parse_target(text):
    """(name, ra_deg, dec_deg) of a catalogue name or 'RA,DEC' in degrees;
    (``'zenith_pass'``, None, None) for the stress case. Raises ValueError."""
    text = text.strip()
    if text == 'zenith_pass':
        return text, None, None
    for name, (ra, dec) in STARS.items():
        if name.lower() == text.lower():
            return name, ra, dec
    parts = text.split(',')
    try:
        ra, dec = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"a star name ({', '.join(STARS)}), 'zenith_pass' or 'RA,DEC' in "
                         f'degrees, got {text!r}') from None
    if not (0.0 <= ra < 360.0 and -90.0 <= dec <= 90.0):
        raise ValueError(f'RA in [0, 360) and Dec in [-90, 90] degrees, got {text!r}')
    return f'RA {ra:g} Dec {dec:g}', ra, dec

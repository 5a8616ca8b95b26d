"""The latency windows the nodes report: the same figures as sorting, at 1 us."""
import math
import random

import pytest

from lamost_mount.ros import diagnostics
from lamost_mount.ros.diagnostics import LatencyWindow, percentiles


def test_median_and_p99_are_those_of_the_sorted_window_to_the_microsecond():
    rng = random.Random(3)
    w = LatencyWindow()
    values = [rng.lognormvariate(5.5, 0.6) for _ in range(20_011)]
    for v in values:
        w.append(v)
    ref = percentiles(values, 'x')
    got = w.summary('x')
    for key in ('x_median_us', 'x_p99_us'):
        assert got[key] == math.floor(ref[key])
    assert got['x_max_us'] == ref['x_max_us']


def test_the_window_forgets_the_oldest_but_the_max_is_since_the_start(monkeypatch):
    monkeypatch.setattr(diagnostics, 'WINDOW', 100)
    w = LatencyWindow()
    for v in [5000.0] * 100 + [10.0] * 100:
        w.append(v)
    s = w.summary('x')
    assert len(w) == 100 and s['x_median_us'] == 10.0 and s['x_p99_us'] == 10.0
    assert s['x_max_us'] == 5000.0


@pytest.mark.parametrize('value, binned', [(-3.0, 0.0), (1e9, diagnostics.BINS - 1)])
def test_out_of_range_values_land_in_the_end_bins(value, binned):
    w = LatencyWindow()
    w.append(value)
    assert w.summary('x')['x_median_us'] == binned
    assert w.summary('x')['x_max_us'] == value


def test_empty_window_reports_nothing():
    assert LatencyWindow().summary('x') == {}


def test_tick_rate_counts_samples_between_the_first_and_the_latest_tick():
    """The realtime encoder's rate leaves the start-up's and the end's waits out: 1000
    ticks 1 ms apart are 1 kHz whatever came before the first; a schedule that fell
    behind reads slower."""
    from lamost_mount.ros.diagnostics import TickRate
    r = TickRate()
    assert r.rate_hz() is None
    r.tick(5_000_000_000, 0)
    assert r.rate_hz() is None                 # one tick: no rate yet
    for k in range(1, 1000):
        r.tick(5_000_000_000 + k * 1_000_000, k)
    assert abs(r.rate_hz() - 1000.0) < 1e-9
    r.tick(5_000_000_000 + 1100 * 1_000_000, 1000)   # the last tick 100 ms late
    assert abs(r.rate_hz() - 1000.0 / 1.1) < 1e-6

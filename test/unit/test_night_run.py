"""A night of fields offline (lamost-mount-night): per field the slew in the operated loop,
the exposure in the fast loop; the table, the JSON rows and the figure."""
import json
import math
import os

import numpy as np
import pytest

from lamost_mount.core.loop import night
from lamost_mount.core.sky.night import plan_from_dict, schedule
from lamost_mount.tools.cli import load_scenario
from lamost_mount.tools.offline import night as night_cli

pytestmark = pytest.mark.unit
pytest.importorskip('astropy')

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
BASE = os.path.join(ROOT, 'config', 'operations.yaml')
#: two fields of the default night 15 deg apart, and one the altitude range refuses
FIELDS = [{'name': 'F02', 'ra_deg': 35.28, 'dec_deg': 5, 'exposure_s': 4},
          {'name': 'LOW', 'ra_deg': 35.28, 'dec_deg': -60, 'exposure_s': 4},
          {'name': 'F03', 'ra_deg': 31.94, 'dec_deg': 20, 'exposure_s': 4}]


def _plan(park=(0.0, 45.0)):
    return plan_from_dict({'start_utc': '2026-12-21T11:00:00', 'fields': FIELDS,
                           'park_deg': list(park), 'settle_s': 2.0})


@pytest.fixture(scope='module')
def plan_file(tmp_path_factory):
    """The plan parked 1 deg from its first field (a short first slew)."""
    import yaml
    base = load_scenario(BASE)
    first = schedule(_plan(), night.night_limits(base))[0]
    park = (first.az_deg[0] - 1.0, first.alt_deg[0] - 0.5)
    path = tmp_path_factory.mktemp('night') / 'plan.yaml'
    path.write_text(yaml.safe_dump({'start_utc': '2026-12-21T11:00:00', 'fields': FIELDS,
                                    'park_deg': list(park), 'settle_s': 2.0}))
    return str(path)


@pytest.fixture(scope='module')
def run(plan_file, tmp_path_factory):
    out = tmp_path_factory.mktemp('night_out')
    code = night_cli.main([plan_file, '--workers', '0', '--quiet', '--json',
                           str(out / 'rows.json'), '--plot', str(out)])
    assert code == 0
    return json.loads((out / 'rows.json').read_text()), out


def test_every_observed_field_has_its_slew_and_exposure_figures(run):
    rows, _ = run
    assert [r['field'] for r in rows] == ['F02', 'LOW', 'F03']
    for row in (rows[0], rows[2]):
        assert not row['refused']
        for axis in ('azimuth', 'altitude'):
            a = row['axes'][axis]
            assert a['slew_time_s'] > 0 and a['settle_s'] is not None
            assert a['final_state'] == 'operation_enabled'
            assert a['engine'] == 'fast'
            # the tracking figures of the default star scenario's HOSM (docs/results.md)
            assert 0 < a['rms_arcsec'] < 0.02 and a['rms_arcsec'] <= a['max_arcsec'] < 0.1
            assert a['slew_copper_j'] > 0 and a['exposure_copper_j'] > 0
    # the second slew is the longer one (15 deg against about 1)
    assert rows[2]['axes']['azimuth']['slew_time_s'] > rows[0]['axes']['azimuth']['slew_time_s']


def test_a_refused_field_says_why_and_takes_no_time(run):
    rows, _ = run
    assert 'leaves the range' in rows[1]['refused'] and rows[1]['axes'] == {}
    assert rows[2]['start_s'] > rows[0]['start_s'] + rows[0]['exposure_s']


def test_the_figure_is_written(run):
    _, out = run
    assert (out / 'night.png').stat().st_size > 10_000


def test_the_slew_starts_where_the_previous_field_ended(plan_file):
    from lamost_mount.core.sky.night import load_plan
    base = load_scenario(BASE)
    plan = load_plan(plan_file)
    jobs = night.field_jobs(base, plan, schedule(plan, night.night_limits(base)))
    assert jobs[0].start_deg == plan.park_deg
    assert jobs[2].start_deg == (jobs[0].visit.az_deg[1], jobs[0].visit.alt_deg[1])
    sc = night.slew_scenario(jobs[2])
    # the altitude's plant starts where the axis is; the star is where the schedule put it
    assert sc.for_axis('altitude').altitude_start_deg == pytest.approx(jobs[2].start_deg[1])
    offset = sc.for_axis('azimuth').operations_star_offset_deg
    assert offset == pytest.approx(jobs[2].visit.slew_deg[0], abs=0.5)


def test_energy_is_the_armatures_power_balance():
    sc = load_scenario(BASE).for_axis('azimuth')
    n, i, omega = 1000, 2.0, 1e-3
    tr = {'torque': np.full(n, i * sc.Kt), 'omega': np.full(n, omega)}
    e_in, e_cu = night.energy(sc, tr)
    t = n * sc.ts
    assert e_cu == pytest.approx(sc.R * i * i * t)
    assert e_in == pytest.approx(e_cu + sc.Kt * i * sc.gear_ratio * omega * t)


@pytest.mark.parametrize('argv, words', [
    (['--workers', '-1'], '--workers must be >= 0'),
    (['--exposure-s', 'nan'], '--exposure-s must be >= 0.001')])
def test_bad_arguments_are_refused_with_the_option(plan_file, argv, words, capsys):
    with pytest.raises(SystemExit):
        night_cli.main([plan_file, *argv])
    assert words in capsys.readouterr().err


def test_a_missing_plan_is_refused(tmp_path, capsys):
    assert night_cli.main([str(tmp_path / 'none.yaml'), '--workers', '0']) == 2
    assert 'none.yaml' in capsys.readouterr().err


@pytest.mark.slow
def test_the_dask_cluster_gives_the_serial_rows(plan_file, run, tmp_path):
    rows, _ = run
    code = night_cli.main([plan_file, '--workers', '2', '--quiet', '--json',
                           str(tmp_path / 'rows.json')])
    assert code == 0
    assert json.loads((tmp_path / 'rows.json').read_text()) == rows
    assert math.isfinite(rows[0]['axes']['azimuth']['rms_arcsec'])

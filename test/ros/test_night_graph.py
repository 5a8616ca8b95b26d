"""A short night in the graph (config/nights/short.yaml), driven by the TCS client
(examples/tcs_night.py) on the operated mount: take control, enable, per field slew,
stream, in position, expose; stop, disable, release. In lockstep every field is reached
and tracked as the offline night (lamost-mount-night) tracks it; in real time the sequence
completes or ends safe (its accuracy there is the host's: tools/bench/night_graph.py). A
field's exposure on the TCS's stream, replayed into the lockstep graph by a client, gives
the offline figures bit for bit (tools/bench/replay.py)."""
import numpy as np
import pytest

from lamost_mount.core.loop.night import run_exposure
from lamost_mount.tools.bench import replay
from lamost_mount.tools.bench.night_graph import PLAN, field_rows, run_night
from lamost_mount.tools.offline import night as night_cli
from test_graph import assert_no_node_left


def _night(m, out, err, code, fields=3):
    assert 'failure' not in m and code == 0, (m.get('failure'), out, err)
    assert f'{fields} fields observed' in out, out
    for axis in ('azimuth', 'altitude'):
        rep = m['operations'][axis]
        assert len(rep['slews']) == fields, rep
        assert rep['final_state'] == 'switch_on_disabled' and rep['final_brake'] == 'engaged'
    tr = m['trajectory']
    assert int(tr['trajectories']) > 20 * 4 * fields * 0.8, tr       # 20 Hz over exposures
    assert int(tr['trajectories_refused']) <= 0.1 * int(tr['trajectories']), tr
    return m['operations']


def _offline(plan):
    """The same night offline (lamost-mount-night): its rows."""
    args = night_cli.parse_args([plan, '--workers', '0', '--quiet'])
    _, jobs = night_cli.night_jobs(args)
    return night_cli.run_jobs(jobs, 0, True)


def test_a_short_night_in_lockstep_tracks_as_the_offline_night(domain):
    m, out, err, code = run_night(PLAN, 'lockstep', domain)
    ops = _night(m, out, err, code)
    for axis in ('azimuth', 'altitude'):
        for fig in ops[axis]['slews']:
            assert fig['settle_s'] is not None and fig['settle_s'] < 1.0, fig
            assert fig['track_s'] >= 4.0, fig
    assert len(field_rows(m)) == 3
    assert_no_node_left(domain)
    # the live client against the offline night, per axis over the three fields: the mean
    # tracking RMS within 25 % (4 s windows of a noisy error: one field's RMS scatters by
    # ~15 %; the graph tracks from the slew's end, the offline exposure from rest on the
    # track)
    rows = _offline(PLAN)
    for axis in ('azimuth', 'altitude'):
        live = np.mean([f['track_rms_arcsec'] for f in ops[axis]['slews']])
        offline = np.mean([r['axes'][axis]['rms_arcsec'] for r in rows])
        assert abs(live / offline - 1.0) < 0.25, (axis, live, offline)


@pytest.mark.slow                      # realtime accuracy is the bench's
def test_a_short_night_in_real_time_completes_or_ends_safe(domain):
    """On a host that keeps the schedule the night completes; where the host stalls the
    controller past the drive's watchdog the drive stops and the client aborts the
    night with the drive's reason. Either way the axes end at rest on their brakes."""
    m, out, err, code = run_night(PLAN, 'realtime', domain)
    assert 'failure' not in m, m.get('failure')
    if code == 0:
        _night(m, out, err, code)
    else:
        assert code == 1 and 'the night is aborted' in out, (out, err)
    for axis in ('azimuth', 'altitude'):
        rep = m['operations'][axis]
        assert rep['final_state'] == 'switch_on_disabled' and rep['final_brake'] == 'engaged'
    assert_no_node_left(domain)


def test_a_replayed_stream_gives_the_offline_exposure_bit_for_bit(domain):
    """The first field's exposure on the TCS's stream (lamost-mount-night --stream): the
    lockstep graph fed the same messages by a client gives the offline figures to the
    bit, and those are the night's row."""
    job = replay.field_job(PLAN, 0)
    sc, messages, figs = replay.offline(job)
    m = replay.in_graph(sc, messages, domain)
    code, out, err = m['client']
    assert 'failure' not in m and code == 0, (m.get('failure'), out, err)
    assert f'{len(messages)} of {len(messages)} messages sent' in out
    assert int(m['trajectory']['trajectories_refused']) == 0, m['trajectory']
    row = run_exposure(job)
    for axis, fig in figs.items():
        assert {k: m['axes'][axis][k] for k in replay.FIGURES} == fig, axis
        assert (row[axis]['rms_arcsec'], row[axis]['max_arcsec']) == (
            fig['position_error_rms_arcsec'], fig['position_error_max_arcsec'])
    assert_no_node_left(domain)

"""A short night in the graph (config/nights/short.yaml), driven by the TCS client
(examples/tcs_night.py) on the operated mount: take control, enable, per field slew,
stream, in position, expose; stop, disable, release. In lockstep every field is reached
and tracked as the offline operated loop tracks a star; in real time the sequence
completes or ends safe (its accuracy there is the host's: tools/bench/night_graph.py)."""
import pytest

from lamost_mount.tools.bench.night_graph import PLAN, field_rows, run_night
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


def test_a_short_night_in_lockstep(domain):
    m, out, err, code = run_night(PLAN, 'lockstep', domain)
    ops = _night(m, out, err, code)
    for axis, bound in (('azimuth', 0.008), ('altitude', 0.012)):
        for fig in ops[axis]['slews']:
            # in position at the profile's end, then the offline operated figures
            # (docs/results.md: 0.0039" / 0.0070" RMS after in position at 1 kHz)
            assert fig['settle_s'] is not None and fig['settle_s'] < 1.0, fig
            assert fig['track_s'] >= 4.0 and fig['track_rms_arcsec'] < bound, fig
    assert len(field_rows(m)) == 3
    assert_no_node_left(domain)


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

"""A star track through the node graph: the controller node builds the same
astropy track as the offline simulator, and lockstep equals it bit for bit."""
import pytest

from lamost_mount.core.config import Scenario
from lamost_mount.core.loop.servo import simulate
from lamost_mount.tools.graph import run_graph
from test_graph import assert_no_node_left

pytest.importorskip('astropy')


def test_star_track_in_the_graph_reproduces_offline(domain):
    sc = Scenario(reference='star', star_target='Capella', duration_s=2.0, settle_s=1.0)
    m = run_graph(sc, domain_id=domain, progress=False)
    off, _ = simulate(sc)
    assert 'failure' not in m, m
    assert m['samples_missing'] == 0
    for key in ('position_error_rms_arcsec', 'position_error_max_arcsec', 'voltage_rms'):
        assert m[key] == off[key], key
    assert_no_node_left(domain)


def test_the_launcher_scores_against_the_track_it_was_given(domain):
    """run_graph(reference_obj=...) scores the run against that object (the launcher's
    star track, not computed a second time): the track of another star scores the
    same run far off, the run's own track as the offline simulator."""
    from lamost_mount.core.sky.reference import on_track, sky_of
    sc = Scenario(reference='star', star_target='Capella', duration_s=1.0, settle_s=0.5)
    sc, own = on_track(sc, sky_of(sc))
    _, other = on_track(sc, sky_of(sc.replace(star_target='Vega')))
    off, _ = simulate(sc, reference_obj=own)
    m = run_graph(sc, domain_id=domain, progress=False, reference_obj=own)
    assert m['position_error_rms_arcsec'] == off['position_error_rms_arcsec']
    m = run_graph(sc, domain_id=domain, progress=False, reference_obj=other)
    assert m['position_error_rms_arcsec'] > 1000 * off['position_error_rms_arcsec']
    assert_no_node_left(domain)

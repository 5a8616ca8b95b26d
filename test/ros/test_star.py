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

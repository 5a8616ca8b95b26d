"""A user's own controller (examples/pid_controller.py, written against the topics
alone) replaces the emulator's controller: it answers every sample and tracks."""
import os
import sys

from lamost_mount.core.config import Scenario
from lamost_mount.tools.graph import run_graph
from test_graph import REPO, assert_no_node_left

PID = [sys.executable, os.path.join(REPO, 'examples', 'pid_controller.py')]


def test_a_foreign_pid_drives_the_lockstep_graph(domain):
    """Lockstep: every sample answered by the foreign node, the error near the robust
    PID's offline figure (0.0127" RMS with acceleration feed-forward)."""
    sc = Scenario(duration_s=3.0, settle_s=1.0)
    m = run_graph(sc, domain_id=domain, progress=False, external={'controller': PID})
    assert 'failure' not in m, (m.get('failure'), m.get('logs'))
    assert m['samples_missing'] == 0 and m['layout'] == 'processes'
    assert m['position_error_rms_arcsec'] < 0.03, m['position_error_rms_arcsec']
    assert m['controller_commands'] == 0           # the package's controller never ran
    assert_no_node_left(domain)


def test_a_foreign_pid_drives_the_realtime_graph(domain):
    """Realtime 250 Hz, servo layout (the observer alone beside the plant, the PID its
    own process), delay compensation: the observer's prediction is stamped one sample
    ahead and the PID answers with that stamp; its commands drive the plant. How well
    it tracks depends on the machine and its load: measured 0.019" RMS at 250 Hz with
    compensation and 0.016" at 500 Hz on an idle machine, not at 1 kHz (a stock rclpy
    node answers 88 % of the samples late there) - lamost-mount-bench prints it."""
    sc = Scenario(mode='realtime', rate_hz=250.0, delay_compensation=True, duration_s=6.0,
                  settle_s=2.0)
    m = run_graph(sc, domain_id=domain, progress=False, layout='servo',
                  external={'controller': PID})
    n = 1500
    assert 'failure' not in m, (m.get('failure'), m.get('logs'))
    assert m['answered_commands'] + m['missed_commands'] == n - 1
    assert m['answered_commands'] > 0.5 * n, m
    assert m['controller_commands'] == 0           # the package's controller never ran
    print(f"\n  foreign PID, realtime 250 Hz + compensation: RMS "
          f"{m['position_error_rms_arcsec']:.4f}\", late {m['late_commands']}")
    assert_no_node_left(domain)


def test_a_foreign_pid_drives_both_axes(domain):
    """Two axes: the foreign node finds both joints in the observer's estimate and
    answers with one voltage per axis (x azimuth, y altitude); both axes track."""
    sc = Scenario(axes='azimuth,altitude', duration_s=3.0, settle_s=1.0)
    m = run_graph(sc, domain_id=domain, progress=False, external={'controller': PID})
    assert 'failure' not in m, (m.get('failure'), m.get('logs'))
    assert m['samples_missing'] == 0 and m['controller_commands'] == 0
    for axis, a in m['axes'].items():
        assert a['position_error_rms_arcsec'] < 0.03, (axis, a['position_error_rms_arcsec'])
    assert_no_node_left(domain)

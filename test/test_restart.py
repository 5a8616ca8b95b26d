"""Node failures and lossy transport against the real nodes (DDS, one domain per test):
restarts of each node, the controller's degraded law, injected loss and delay."""
import pytest

from lamost_mount.launch import run_graph
from lamost_mount.scenario import Scenario
from lamost_mount.sim import simulate
from test_graph import assert_no_node_left

SAME = ('position_error_rms_arcsec', 'position_error_max_arcsec', 'voltage_rms',
        'disturbance_estimate_nrmse')


def assert_same_as_offline(m, sc):
    off, _ = simulate(sc)
    assert 'failure' not in m, m
    diag = {k: m.get(k) for k in ('resent_samples', 'observer_gaps', 'observer_resyncs',
                                  'observer_voltage_mismatch', 'degraded_entries')}
    for key in SAME:
        assert m[key] == off[key], (key, diag)


def test_lockstep_with_loss_and_delay_on_both_paths_reproduces_offline(domain):
    """The nodes inject the same seeded faults as the simulator: bit for bit."""
    sc = Scenario(duration_s=3.0, settle_s=1.0, command_drop_probability=0.1,
                  command_extra_delay_s=0.002, encoder_drop_probability=0.1,
                  encoder_extra_delay_s=0.002)
    m = run_graph(sc, domain_id=domain, progress=False)
    assert_same_as_offline(m, sc)
    assert 200 < m['injected_command_losses'] < 400           # 10 % of 3000
    assert 200 < m['injected_encoder_losses'] < 400
    assert_no_node_left(domain)


@pytest.mark.parametrize('node', ['controller', 'plant'])
def test_lockstep_node_killed_and_restarted_leaves_the_run_unchanged(domain, node):
    """Lockstep time stops while a node is down: a restarted controller (memoryless
    HOSM) or a plant resumed from its checkpoint continue the run exactly."""
    sc = Scenario(duration_s=3.0, settle_s=1.0)
    m = run_graph(sc, domain_id=domain, progress=False, faults=[(node, 1.5)])
    assert m['restarts'] == {node: 1}
    (ev,) = m['interruptions']
    assert ev['node'] == node and ev['exit_code'] == -9 and ev['back_sim_s'] is not None
    assert_same_as_offline(m, sc)
    assert_no_node_left(domain)


@pytest.mark.parametrize('compensation', [False, True])
def test_killed_observer_degraded_law_then_nominal_accuracy(domain, compensation):
    """Observer killed: the controller drives on its degraded law, the launcher
    restarts the observer, the nominal law returns and with it nominal accuracy
    (also with delay compensation, where estimates are stamped one sample ahead).

    The outage's simulated length depends on how fast the new process comes up;
    what follows it does not: the restarted observer joins at one sample, the
    degraded law waits for its estimates from there (lockstep pacing), and the
    nominal law takes over on its observer_recovery_periods-th estimate - so the
    degraded law ends right before that estimate's sample, and (unless the new
    observer restarted its estimate) the degraded commands are the missing
    samples plus recovery_periods - 1,
    and the recovery is the offline simulator's (0.6 s; measured 0.6 s in 6 runs,
    outages 0.9-2.8 s; 0.6-2.2 s before the pacing, when the degraded law ran the
    plant on while the controller's reader was still matching the new writer)."""
    sc = Scenario(duration_s=7.0, settle_s=1.0, delay_compensation=compensation,
                  command_delay_steps=int(compensation))
    m = run_graph(sc, domain_id=domain, progress=False, faults=[('observer', 2.5)])
    assert 'failure' not in m, m
    assert m['restarts'] == {'observer': 1}
    assert m['degraded_entries'] == 1 and m['degraded_exits'] == 1
    assert m['degraded_commands'] > 100
    (ev,) = m['interruptions']
    assert ev['error_max_during_arcsec'] < 0.5                 # held, not lost
    # paced: the degraded law answers up to the sample before the recovering estimate's
    # (most runs exactly); it can run ahead only while the controller's reader is still
    # matching the new observer's writer (seen: 136 and 224 samples), never by a run
    ahead = m['last_degraded_sample'] - (m['recovered_at_sample'] - 1)
    assert 0 <= ahead < sc.observer_recovery_periods, m
    # and that estimate came recovery_periods estimates into the observer's run: the
    # degraded commands are the missing samples + recovery_periods - 1 (+1 when the dying
    # observer's last estimate reached the recorder, not the controller; more when the new
    # observer restarted its estimate after it joined, counted as its resyncs)
    extra = m['degraded_commands'] - (ev['missing_samples'] + sc.observer_recovery_periods - 1)
    assert extra - ahead in (0, 1) or m['observer_resyncs'] > 0, m
    assert ev['recovery_s'] is not None and ev['recovery_s'] <= 2.0
    assert_no_node_left(domain)


def test_realtime_controller_restart_restores_tracking(domain):
    """Realtime 250 Hz: controller killed -> drive in its safe state (0 V) -> restarted
    -> tracking back within its range before the fault (for 1 s every 0.2 s window below
    1.5x the worst one before) within 6 s of its first command (measured 0.4-3.2 s in 4
    runs: at 0 V the mount drifts 6-60" in the outage, and the realtime loop, with its late
    commands, takes longer than the offline one, 0.5 s, to pull that back. Without the 1 s
    hold - until the last window above it - 3.0-5.6 s and once never in 7 runs: the
    realtime loop here has excursions of its own, fault or not)."""
    sc = Scenario(mode='realtime', rate_hz=250.0, delay_compensation=True,
                  duration_s=12.0, settle_s=2.0, command_timeout_periods=5)
    m = run_graph(sc, domain_id=domain, progress=False, faults=[('controller', 5.0)])
    assert 'failure' not in m, m
    assert m['safe_state_entries'] >= 1
    (ev,) = m['interruptions']
    assert ev['missing_samples'] > 0                            # the loop went on without it
    assert ev['recovery_s'] is not None and ev['recovery_s'] <= 6.0, ev
    assert_no_node_left(domain)


def test_realtime_command_loss_and_delay_stay_bounded(domain):
    """Realtime 250 Hz, 10 % of the commands lost and 2 ms added to the rest (no delay
    compensation: it predicts exactly one sample). Stated bound: RMS < 4", max < 20"
    (measured 1.8" / 7.3"; 0.8" / 8.4" without the faults)."""
    sc = Scenario(mode='realtime', rate_hz=250.0, duration_s=8.0, settle_s=2.0,
                  command_drop_probability=0.1, command_extra_delay_s=0.002)
    m = run_graph(sc, domain_id=domain, progress=False)
    assert 'failure' not in m, m
    n = m['injected_command_losses']
    assert 0.05 * 2000 < n < 0.15 * 2000
    assert m['safe_state_entries'] == 0
    assert m['position_error_rms_arcsec'] < 4.0 and m['position_error_max_arcsec'] < 20.0
    assert_no_node_left(domain)

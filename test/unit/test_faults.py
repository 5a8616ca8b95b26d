"""Fault injection and degraded operation in the library (no ROS): lossy and
delayed links, the observer without / with late measurements, the controller's
degraded law while the observer is out."""
import math

import numpy as np
import pytest

from lamost_mount.core.loop.link import LossyLink, delay_steps
from lamost_mount.core.metrics import recovery_time
from lamost_mount.core.estimation.observer import AdaptiveObserver
from lamost_mount.core.physics.plant import MountPlant
from lamost_mount.core.config import ConfigError, Scenario
from lamost_mount.core.loop.servo import simulate
from lamost_mount.core.control.supervisor import DegradedLaw, ObserverWatch
from lamost_mount.core.units import rad_to_arcsec
from lamost_mount.core.streams import make_rng

CONST_D = dict(friction_enabled=False, wind_gust_amplitude=0.0, cogging_amplitude=0.0,
               position_noise_arcsec=0.0)


def test_link_delays_exactly_and_loses_at_the_given_rate():
    link = LossyLink(0.0, 3)
    out = [link.transmit(k) for k in range(10)]
    assert out == [None, None, None, 0, 1, 2, 3, 4, 5, 6]
    lossy = LossyLink(0.1, 0, make_rng(1, 'x'))
    got = [lossy.transmit(k) for k in range(20000)]
    lost = sum(v is None for v in got)
    assert lossy.dropped == lost
    assert abs(lost / 20000 - 0.1) < 0.01          # 4.7 sigma of a binomial
    assert delay_steps(0.002, 1000.0) == 2 and delay_steps(0.0004, 1000.0) == 0
    with pytest.raises(ValueError):
        LossyLink(1.0, 0, make_rng(1, 'x'))


def open_loop_with_losses(sc, obs, loss_every, seconds=3.0):
    plant = MountPlant.from_scenario(sc)
    plant.T = 5.0
    errs = []
    for k in range(int(round(seconds * sc.rate_hz))):
        tr = plant.truth()
        est = obs.coast() if (k % loss_every == 1 and k > 1) else obs.correct(tr.theta, tr.omega)
        errs.append((est.position - tr.theta, est.disturbance - tr.disturbance))
        u = plant.step(3.0 * math.sin(5.0 * k * sc.ts), sc.ts)
        obs.predict(u)
    return np.array(errs)


def test_observer_converges_with_a_third_of_the_measurements_lost():
    sc = Scenario(**CONST_D)
    design = sc.replace(position_noise_arcsec=0.001)
    e = open_loop_with_losses(sc, AdaptiveObserver.from_scenario(design), 3, 6.0)
    ref = open_loop_with_losses(sc, AdaptiveObserver.from_scenario(design), 10 ** 9, 6.0)
    tail, ref_tail = e[-1000:], ref[-1000:]
    assert np.all(np.isfinite(e))
    assert np.max(np.abs(tail[:, 0])) < 1e-9          # rad
    assert np.max(np.abs(tail[:, 1])) < 0.03          # N*m of a 2 N*m disturbance
    assert np.max(np.abs(e[1000:2000, 1])) > np.max(np.abs(tail[:, 1]))   # still converging
    assert np.max(np.abs(tail[:, 1])) < 1.5 * np.max(np.abs(ref_tail[:, 1]))


def test_forecast_is_repeated_lookahead_and_leaves_the_state():
    sc = Scenario()
    obs = AdaptiveObserver.from_scenario(sc)
    obs.correct(1e-5, 2e-6)
    x = obs.x.copy()
    a = obs.lookahead(3.0)
    b = obs.forecast([3.0])
    assert a == b
    assert obs.forecast([]).position == float(obs._xf[0])
    assert np.array_equal(obs.x, x)


def test_no_faults_configured_means_the_nominal_loop():
    sc = Scenario(duration_s=2.0, settle_s=1.0)
    base, _ = simulate(sc)
    same, _ = simulate(sc.replace(command_drop_probability=0.0, encoder_extra_delay_s=0.0,
                                  degraded_law='zero'))
    assert base['position_error_rms_arcsec'] == same['position_error_rms_arcsec']


def test_command_loss_and_delay_give_the_stated_bounded_degradation():
    """10 % command loss + 2 ms delay (README, Robustness): worse than nominal,
    within 0.15" RMS and 0.6" max on the sine (measured 0.066" / 0.35")."""
    sc = Scenario(duration_s=10.0, settle_s=3.0)
    nominal, _ = simulate(sc)
    m, tr = simulate(sc.replace(command_drop_probability=0.1, command_extra_delay_s=0.002))
    assert np.all(np.isfinite(tr['voltage'])) and np.max(np.abs(tr['voltage'])) <= 48.0
    assert m['position_error_rms_arcsec'] > 2 * nominal['position_error_rms_arcsec']
    assert m['position_error_rms_arcsec'] < 0.15
    assert m['position_error_max_arcsec'] < 0.6


def test_encoder_loss_and_delay_are_absorbed_by_the_observer():
    sc = Scenario(duration_s=10.0, settle_s=3.0)
    nominal, _ = simulate(sc)
    m, _ = simulate(sc.replace(encoder_drop_probability=0.1, encoder_extra_delay_s=0.002))
    assert m['position_error_rms_arcsec'] < 2.0 * nominal['position_error_rms_arcsec']


def test_watch_degrades_after_the_timeout_and_recovers_after_fresh_estimates():
    w = ObserverWatch(timeout_periods=5, recovery_periods=3, lockstep=False)
    assert not any(w.note_encoder(k) for k in range(10))     # not armed: waits
    for k in range(10):
        assert not w.note_encoder(k)
        w.note_state(k)
    assert not any(w.note_encoder(k) for k in range(10, 15))     # 5 samples: not yet
    assert w.note_encoder(15) and w.entries == 1
    for k in range(16, 18):
        w.note_encoder(k)
        assert not w.note_state(k)
    w.note_encoder(18)
    assert w.note_state(18) and not w.degraded and w.exits == 1
    # lockstep: frozen time; RESENDS (4) re-sends of a sample without its estimate
    ws = ObserverWatch(5, 3, lockstep=True)
    assert not any(ws.note_encoder(0) for _ in range(6))   # before the first estimates: wait
    for k in range(3):
        ws.note_encoder(k)
        ws.note_state(k)
    assert not any(ws.note_encoder(3) for _ in range(4))   # the sample and 3 re-sends
    assert ws.note_encoder(3)
    # lockstep recovery: consecutive estimates after the entry sample; a repeat
    # does not count twice, a gap (the observer restarted its estimate) restarts the count
    assert not ws.note_state(3)                              # the entry sample itself
    assert not ws.note_state(4) and not ws.note_state(4) and not ws.note_state(5)
    assert not ws.note_state(9) and not ws.note_state(10)    # gap: 9, 10 is a run of 2
    assert ws.degraded
    assert ws.note_state(11) and not ws.degraded and ws.exits == 1
    # with the observer's age of its estimate (the node's protocol): holes in what
    # arrives do not matter, a restart of the estimate does
    wa = ObserverWatch(5, 3, lockstep=True)
    for k in range(3):
        wa.note_encoder(k)
        wa.note_state(k, age=k)
    for _ in range(4):
        wa.note_encoder(3)
    assert wa.note_encoder(3)
    assert not wa.note_state(5, age=0) and not wa.note_state(7, age=0)   # restarted again
    assert not wa.note_state(8, age=1)
    assert wa.note_state(10, age=2) and wa.exits == 1   # its 3rd estimate; 9 never came
    # realtime with wall time: a controller behind on its own queue (estimates still
    # arriving) does not call the observer stale
    wt = ObserverWatch(5, 3, lockstep=False, ts=0.001)
    for k in range(3):
        wt.note_encoder(k, now=k * 0.001)
        wt.note_state(k, now=k * 0.001)
    assert not wt.note_encoder(20, now=0.004)          # 18 samples ahead, 2 ms since
    assert wt.note_encoder(21, now=0.010)              # 8 ms without an estimate
    # ... and recovers by the same rule: estimates 8 samples behind the newest encoder
    # sample but coming every period (its process catching up) count as fresh; one
    # that is behind and comes after more than timeout_s restarts the count
    t = 0.010
    for k in range(3, 5):
        t += 0.001
        wt.note_encoder(k + 8 + 21, now=t)
        assert not wt.note_state(k + 21, now=t)
    t += 0.006
    wt.note_encoder(34, now=t)
    assert not wt.note_state(26, now=t) and wt.fresh == 0      # 6 ms after the one before
    for k in range(27, 29):
        t += 0.001
        wt.note_encoder(k + 8, now=t)
        assert not wt.note_state(k, now=t)
    t += 0.001
    wt.note_encoder(37, now=t)
    assert wt.note_state(29, now=t) and not wt.degraded and wt.exits == 1
    # with the observer's age: a stale estimate does not restart the run its age
    # shows (the processes were held back, the observer did not restart); a restart
    # of the estimate does
    wg = ObserverWatch(5, 100, lockstep=False, ts=0.001)
    for k in range(100):
        wg.note_encoder(k, now=k * 0.001)
        wg.note_state(k, now=k * 0.001, age=k)
    assert wg.note_encoder(110, now=0.110)                   # 11 ms: degraded
    assert not wg.note_state(101, now=0.111, age=101)        # stale: 9 behind, 11 ms
    assert wg.note_state(111, now=0.112, age=111) and wg.exits == 1
    assert wg.note_encoder(130, now=0.130) and wg.entries == 2
    assert not wg.note_state(130, now=0.131, age=0)          # the observer restarted
    assert not wg.note_state(228, now=0.229, age=98)
    assert wg.note_state(229, now=0.230, age=99) and wg.exits == 2


def outage_errors(law):
    sc = Scenario(duration_s=14.0, settle_s=3.0, observer_outage_start_s=6.0,
                  observer_outage_s=2.0, degraded_law=law)
    _, tr = simulate(sc)
    e = rad_to_arcsec(tr['theta'] - tr['ref'])
    t = tr['t']

    def rms(a, b):
        s = (t >= a) & (t < b)
        return float(np.sqrt(np.mean(e[s] ** 2))), float(np.max(np.abs(e[s])))
    return rms(3, 6), rms(6, 8), rms(10, 14), tr


@pytest.mark.parametrize('law,bound_rms,bound_max', [('levant', 0.1, 0.5), ('pid', 0.2, 1.5)])
def test_degraded_law_holds_the_mount_through_an_observer_outage(law, bound_rms, bound_max):
    before, during, after, tr = outage_errors(law)
    assert np.all(np.isfinite(tr['voltage'])) and np.max(np.abs(tr['voltage'])) <= 48.0
    assert during[0] < bound_rms and during[1] < bound_max
    # back on the nominal law (observer restarted fresh): nominal accuracy
    assert after[0] < 1.5 * before[0]


def test_without_a_degraded_law_the_outage_is_far_worse():
    _, during_zero, _, _ = outage_errors('zero')
    _, during_levant, _, _ = outage_errors('levant')
    assert during_zero[0] > 20 * during_levant[0]


def test_delay_compensation_with_extra_delay_is_refused():
    with pytest.raises(ConfigError, match='delay_compensation'):
        Scenario(delay_compensation=True, command_delay_steps=1, command_extra_delay_s=0.002)


def test_degraded_law_refuses_unknown_kind():
    with pytest.raises(ValueError):
        DegradedLaw('hold', Scenario())


def test_recovery_time_is_the_end_of_the_last_window_above_the_threshold():
    t = np.arange(0, 5, 0.001)
    e = np.where(t < 1.3, 10.0, 0.1)
    assert recovery_time(t, e, 0.0, 1.0) == pytest.approx(1.4)      # window 1.2-1.4
    assert recovery_time(t, np.full_like(t, 0.1), 0.0, 1.0) == 0.0
    assert recovery_time(t, np.where(t > 4.5, 10.0, 0.1), 0.0, 1.0) is None
    # with a hold: the first 1 s all within range; a later excursion does not count
    late = np.where((t < 1.3) | ((t > 3.0) & (t < 3.1)), 10.0, 0.1)
    assert recovery_time(t, late, 0.0, 1.0) == pytest.approx(3.2)
    assert recovery_time(t, late, 0.0, 1.0, hold_s=1.0) == pytest.approx(1.4)
    short = np.where((t < 1.3) | ((t > 2.0) & (t < 2.1)), 10.0, 0.1)   # 0.6 s good only
    assert recovery_time(t, short, 0.0, 1.0, hold_s=1.0) == pytest.approx(2.2)
    assert recovery_time(t, np.where(t > 4.5, 10.0, 0.1), 0.0, 1.0, hold_s=1.0) == 0.0
    assert recovery_time(t, np.full_like(t, 10.0), 0.0, 1.0, hold_s=1.0) is None

"""Property-based tests (hypothesis): no NaN, no voltage beyond the limit, no crash."""
import math

import numpy as np
from hypothesis import given, settings, strategies as st

from lamost_mount.core.control import factory
from lamost_mount.core.control.hosm import HOSMController
from lamost_mount.core.estimation.observer import AdaptiveObserver
from lamost_mount.core.config import PARAMS, SCHEMA, ConfigError, Scenario

SC = Scenario()
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=500, deadline=None)
@given(finite, finite, finite, st.sampled_from(['levant', 'quasi_continuous']))
def test_hosm_output_finite_and_limited(s, s1, s2, law):
    u = HOSMController(24.0, 48.0, law=law).control(s, s1, s2)
    assert math.isfinite(u) and abs(u) <= 24.0


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite, finite), min_size=1, max_size=30),
       st.sampled_from(['pip', 'pid', 'smc']))
def test_baselines_output_finite_and_limited(inputs, kind):
    ctrl = factory.make_controller(SC.replace(controller=kind))
    for k, v, p, a in inputs:
        u = ctrl.compute((k, v, 0.0, 0.0), p, v, a)
        assert math.isfinite(u) and abs(u) <= SC.voltage_limit


small = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(small, small, st.floats(-1e3, 1e3)), min_size=1, max_size=60),
       st.sampled_from(['scaled', 'constant', 'paper']))
def test_observer_and_hosm_never_nan_on_bounded_inputs(samples, regressor):
    """Arbitrary encoder readings (|y| <= 1 rad) and voltages: estimates stay finite,
    the command stays within the limit (projection bounds the parameters)."""
    obs = AdaptiveObserver.from_scenario(SC.replace(regressor=regressor))
    ctrl = HOSMController.from_scenario(SC)
    for pos, vel, u_ext in samples:
        est = obs.correct(pos, vel)
        assert all(math.isfinite(x) for x in est)
        u = ctrl.compute((0.0, 0.0, 0.0), est.position, est.velocity, est.acceleration)
        assert abs(u) <= SC.voltage_limit
        obs.predict(u_ext)
        assert np.all(np.abs(obs.theta) <= SC.theta_bound)


values = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 12, 10 ** 12),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
                   st.sampled_from(['sine', 'paper', 'levant', 'realtime', 'white']))
keys = st.one_of(st.sampled_from([p.name for p in PARAMS]), st.text(min_size=1, max_size=12))


@settings(max_examples=400, deadline=None)
@given(st.dictionaries(keys, values, max_size=6))
def test_random_configs_accepted_or_refused_with_a_named_key(cfg):
    try:
        sc = Scenario(cfg)
    except ConfigError as exc:
        msg = str(exc)
        assert any(f"'{k}'" in msg for k in list(cfg) + list(SCHEMA)), msg
        return
    for key, val in cfg.items():                 # accepted: the values were taken
        assert key in SCHEMA
        assert getattr(sc, key) == SCHEMA[key].validate(val)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(small, small, st.booleans()), min_size=1, max_size=60),
       st.sampled_from(['levant', 'pid', 'zero']))
def test_lost_samples_and_degraded_laws_never_nan(samples, law):
    """Encoder samples lost at random (coast) and the degraded laws on arbitrary
    encoder readings: finite estimates, commands within the limit."""
    from lamost_mount.core.control.supervisor import DegradedLaw
    obs = AdaptiveObserver.from_scenario(SC)
    fallback = DegradedLaw(law, SC)
    for pos, vel, lost in samples:
        est = obs.coast() if lost else obs.correct(pos, vel)
        assert all(math.isfinite(x) for x in est)
        ref = (0.0, 0.0, 0.0, 0.0)
        fallback.observe(ref, pos, vel)
        u = fallback.compute(ref, pos, vel, 3.0)
        assert math.isfinite(u) and abs(u) <= SC.voltage_limit
        obs.predict(u)
        f = obs.forecast([u, -u])
        assert all(math.isfinite(x) for x in f)

"""The trajectory input on an operated drive (core/track/on_plan.py): the plan's slew up
to the end of its profile, then the holder's stream; no stream on a hold or from another
client; a new plan drops the stream of the one before."""
import math

import numpy as np
import pytest

from lamost_mount.core.operations.program import Plan, Program, hold_plan
from lamost_mount.core.track.follower import Track, TrackRules
from lamost_mount.core.track.on_plan import StreamOnPlan

pytestmark = pytest.mark.unit
RULES = TrackRules(lo=-0.6, hi=0.6, v_max=0.017, a_max=0.034, j_max=0.137)
RATE = 7.3e-5                     # the target moves at 15"/s
RATE_HZ = 1000.0


def slew(k_eff, arrive_s, p0, client='tcs'):
    """A plan from t(k_eff): its profile's end at arrive_s after, then the target track
    (positions p0 + RATE t) at 1 s knots."""
    start_ns = int(k_eff * 1e6)
    times = [0] + [int(round((arrive_s + i) * 1e9)) for i in range(6)]
    pos = [(p0 - 0.01,)] + [(p0 + RATE * (start_ns / 1e9 + t / 1e9),) for t in times[1:]]
    vel = [(0.0,)] + [(RATE,)] * 6
    return Plan(k_eff, start_ns, ('azimuth',), tuple(times), tuple(pos), tuple(vel),
                tuple((0.0,) for _ in times), int(round(arrive_s * 1e9)), client)


def point(t, p0):
    return Track(np.array([t]), np.array([p0 + RATE * t]), np.array([RATE]),
                 np.array([math.nan]))


def stream_on(plan):
    program = Program('azimuth', RATE_HZ, 0.0)
    program.add(plan)
    return StreamOnPlan(program, RULES)


def offer(ref, now, tr, client='tcs'):
    prep = ref.prepare(tr, now)
    return ref.commit(now, prep, None, client)


def test_the_plan_until_its_profile_ends_then_the_holders_stream():
    plan = slew(1000, 2.0, 0.1)                     # start 1 s, profile ends at 3 s
    ref = stream_on(plan)
    assert ref.derivatives(1.5) == plan.track('azimuth').derivatives(1.5)
    assert ref.state(2.0) == 'idle'
    # the stream, sent ahead of the profile's end: its points before 3 s are ignored
    for n in range(40):
        verdict = offer(ref, 2.0 + 0.05 * n, point(2.3 + 0.05 * n, 0.1 + 1e-5))
        assert verdict.accepted or 'minimum advance' in verdict.reason
    assert ref.derivatives(2.9) == plan.track('azimuth').derivatives(2.9)
    # after the profile: the stream (2" above the plan's track here: within the jump
    # tolerance, joined from the plan at the profile's end)
    assert ref.derivatives(3.5)[0] == pytest.approx(0.1 + 1e-5 + RATE * 3.5, abs=1e-12)
    assert ref.state(3.5) == 'tracking'
    assert ref.counters.ignored_late > 0


def test_no_stream_on_a_hold_or_from_another_client():
    program = Program('azimuth', RATE_HZ, 0.0)
    program.add(hold_plan(10, 10_000_000, ['azimuth'], [0.05]))
    ref = StreamOnPlan(program, RULES)
    verdict = offer(ref, 0.5, point(0.8, 0.05))
    assert not verdict.accepted and 'no slew' in verdict.reason
    assert ref.derivatives(1.0)[0] == 0.05
    ref = stream_on(slew(1000, 0.5, 0.1))
    verdict = offer(ref, 1.6, point(1.9, 0.1), client='someone')
    assert not verdict.accepted and "'someone' does not hold" in verdict.reason
    assert ref.counters.refused == {'not_holder': 1}
    assert offer(ref, 1.6, point(1.9, 0.1)).accepted


def test_a_new_plan_drops_the_stream_of_the_one_before():
    first = slew(1000, 0.5, 0.1)
    ref = stream_on(first)
    for n in range(10):
        assert offer(ref, 1.5 + 0.05 * n, point(1.8 + 0.05 * n, 0.1)).accepted
    assert ref.state(2.0) == 'tracking'
    second = slew(3000, 1.0, 0.2)                   # the next field, from 3 s
    ref.program.add(second)
    # from the new plan on: its profile, then (no stream yet) its own target track
    assert ref.derivatives(3.5) == second.track('azimuth').derivatives(3.5)
    assert ref.state(4.5) == 'idle'
    assert ref.derivatives(4.5) == second.track('azimuth').derivatives(4.5)

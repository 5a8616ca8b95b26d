"""evaluation_batch: the truth's and the reference's samples gathered into JointTrajectory
messages of several points (ros/wire.TrajectoryBatch), and the recorder reading them
back sample by sample (ros/recorder_node.decode)."""
from hypothesis import given, settings, strategies as st
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from lamost_mount.core.config import ConfigError, Scenario
from lamost_mount.ros.cdr import Template
from lamost_mount.ros.messages import SampleClock
from lamost_mount.ros.recorder_node import decode, layouts
from lamost_mount.ros.wire import TrajectoryBatch, Wire

CLOCK = SampleClock(1000.0)
TWO = ('azimuth', 'altitude')


def truth_values(k, joints):
    return [(1e-6 * k + j, 0.1 * k, -0.2 * k, 0.5 + j) for j in range(len(joints))]


def sent(batch, samples, values=truth_values):
    out = []
    for k in samples:
        out += batch.add(k, values(k, batch.wire.joints))
    return out


def test_one_sample_per_message_is_the_unbatched_message():
    w = Wire()
    b = TrajectoryBatch(w, 'trajectory', 1, CLOCK)
    (data,) = b.add(5, [(1.0, 2.0, 3.0, 4.0)])
    assert data == w.TRAJECTORY.pack(CLOCK.stamp_ns(5), position=1.0, velocity=2.0,
                                     acceleration=3.0, effort=4.0, age_ns=0)
    r = TrajectoryBatch(w, 'reference', 1, CLOCK)
    (data,) = r.add(5, [(1.0, 2.0, 3.0)])
    assert data == Template('reference').pack(CLOCK.stamp_ns(5), position=1.0, velocity=2.0,
                                              acceleration=3.0)
    assert b.flush() == [] and r.pending == []


@pytest.mark.parametrize('joints', [('azimuth',), TWO])
def test_a_batch_is_a_trajectory_of_consecutive_samples(joints):
    b = TrajectoryBatch(Wire(joints), 'trajectory', 10, CLOCK)
    out = sent(b, range(3, 25))
    assert len(out) == 2 and len(b.pending) == 5       # 3..9, 10..19; 20..24 wait
    out += b.flush()
    for data, first, n in zip(out, (3, 10, 20), (7, 10, 5)):
        m = deserialize_message(data, JointTrajectory)
        assert list(m.joint_names) == list(joints) and len(m.points) == n
        assert CLOCK.index(m.header.stamp) == first
        for i, pt in enumerate(m.points):
            assert CLOCK.index(pt.time_from_start) == i
            want = truth_values(first + i, joints)
            assert list(pt.positions) == [v[0] for v in want]
            assert list(pt.velocities) == [v[1] for v in want]
            assert list(pt.accelerations) == [v[2] for v in want]
            assert list(pt.effort) == [v[3] for v in want]


def test_a_gap_ends_the_batch():
    b = TrajectoryBatch(Wire(), 'reference', 10, CLOCK)
    out = sent(b, [0, 1, 2, 5, 6], lambda k, j: [(float(k), 0.0, 0.0)])
    assert len(out) == 1 and [k for k, _ in b.pending] == [5, 6]
    assert [p.positions[0] for p in deserialize_message(out[0], JointTrajectory).points] == [
        0.0, 1.0, 2.0]


@pytest.mark.parametrize('key,layout', [('truth', 'trajectory'), ('reference', 'reference')])
@pytest.mark.parametrize('joints', [('azimuth',), TWO])
@settings(max_examples=20, deadline=None)
@given(size=st.integers(1, 100), first=st.integers(0, 1000), n=st.integers(0, 250))
def test_the_recorder_reads_every_sample_of_the_batches(key, layout, joints, size, first, n):
    b = TrajectoryBatch(Wire(joints), layout, size, CLOCK)
    values = truth_values if layout == 'trajectory' else (
        lambda k, j: [v[:3] for v in truth_values(k, j)])
    datas = sent(b, range(first, first + n), values)
    datas += b.flush()
    got = decode(key, datas, layouts(joints)[key], joints, CLOCK)
    want = [(k, tuple((p, a, e if layout == 'trajectory' else 0.0, v)
                      for p, v, a, e in truth_values(k, joints)))
            for k in range(first, first + n)]
    assert got == want


def test_time_from_start_places_a_foreign_point():
    m = JointTrajectory(joint_names=['azimuth'], points=[JointTrajectoryPoint(
        positions=[1.0], velocities=[0.0], accelerations=[0.0])])
    CLOCK.to_msg(7, m.header.stamp)
    CLOCK.duration_to_msg(2, m.points[0].time_from_start)
    data = serialize_message(m)
    assert decode('reference', [data], layouts(('azimuth',))['reference'], ('azimuth',),
                  CLOCK)[0][0] == 9
    # the observer's time_from_start is the estimate's age, not an offset
    assert decode('observer_state', [data], layouts(('azimuth',))['observer_state'],
                  ('azimuth',), CLOCK)[0][0] == 7


def test_evaluation_batch_is_checked():
    assert Scenario(evaluation_batch=10).evaluation_batch == 10
    for bad in (0, 101):
        with pytest.raises(ConfigError, match="'evaluation_batch' must be"):
            Scenario(evaluation_batch=bad)
    with pytest.raises(ConfigError, match="'evaluation_batch' must be 1 with controller"):
        Scenario(evaluation_batch=2, controller='hosm_true_accel')

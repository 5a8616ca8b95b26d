"""The recorder's decoding of a run (ros/recorder_node.decode): reading the messages of
our layout at their fixed offsets, all at once, gives exactly what rclpy's deserializer
gives, message by message, for ours, for rclpy's own bytes and for foreign layouts."""
from hypothesis import given, settings, strategies as st
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from geometry_msgs.msg import Vector3Stamped
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from lamost_mount.ros.cdr import Template
from lamost_mount.ros.messages import SampleClock, frame_of
from lamost_mount.ros.recorder_node import RECORDED, _value, decode, layouts

value = st.floats(allow_infinity=False, allow_nan=False, width=64)
sample = st.integers(0, 10 ** 7)
CLOCK = SampleClock(1000.0)
LAYOUT = {'truth': 'trajectory', 'observer_state': 'trajectory', 'reference': 'reference',
          'applied_voltage': 'vector3_stamped'}


def slow(key, datas, joints):
    """What rclpy's deserializer reads, message by message."""
    out = []
    for data in datas:
        msg = deserialize_message(data, RECORDED[key])
        out.append((CLOCK.index(msg.header.stamp), tuple(_value(key, msg, j) for j in joints)))
    return out


def ours(key, joints, k, vals):
    """Our bytes of sample k (the numbers of vals, one per joint)."""
    t = Template(LAYOUT[key], joints)
    if key == 'applied_voltage':
        return t.pack(CLOCK.stamp_ns(k), **dict(zip('xy', vals)))
    named = dict(position=list(vals), velocity=[v / 2 for v in vals],
                 acceleration=[-v for v in vals])
    if key != 'reference':
        named['effort'] = [v + 1.0 for v in vals]
    return t.pack(CLOCK.stamp_ns(k), **named)


def foreign(key, joints, k, vals, extra=('dome',)):
    """A message of another layout: the joints in reverse order (same length as ours
    for two joints) and ``extra`` ones, another frame id."""
    if key == 'applied_voltage':
        m = Vector3Stamped()
        m.vector.x, m.vector.y = (vals * 2)[:2]
    else:
        names = list(reversed(joints)) + list(extra)
        m = JointTrajectory(joint_names=names, points=[JointTrajectoryPoint(
            positions=list(reversed(vals)) + [9.0] * len(extra), velocities=[0.5] * len(names),
            accelerations=[0.25] * len(names), effort=[] if key == 'reference' else
            [1.0] * len(names))])
    m.header.frame_id = 'elsewhere' if extra else frame_of(joints)
    CLOCK.to_msg(k, m.header.stamp)
    return serialize_message(m)


@pytest.mark.parametrize('joints', [('azimuth',), ('azimuth', 'altitude')])
@pytest.mark.parametrize('key', sorted(RECORDED))
@settings(max_examples=25, deadline=None)
@given(data=st.lists(st.tuples(sample, st.lists(value, min_size=2, max_size=2), st.sampled_from(
    ['ours', 'rclpy', 'foreign', 'swapped'])), max_size=12))
def test_decode_equals_the_deserializer(key, joints, data):
    datas = []
    for k, vals, kind in data:
        vals = vals[:len(joints)]
        b = (foreign(key, joints, k, vals) if kind == 'foreign' else
             foreign(key, joints, k, vals, extra=()) if kind == 'swapped' else
             ours(key, joints, k, vals))
        if kind == 'rclpy':                     # rclpy's own serialization of our message
            b = serialize_message(deserialize_message(b, RECORDED[key]))
        datas.append(b)
    got = decode(key, datas, layouts(joints)[key], joints, CLOCK)
    assert got == slow(key, datas, joints)


def test_decode_reads_our_messages_without_the_deserializer(monkeypatch):
    from lamost_mount.ros import recorder_node

    def refuse(*_):
        raise AssertionError('deserialised')
    monkeypatch.setattr(recorder_node, 'deserialize_message', refuse)
    datas = [ours('truth', ('azimuth',), k, [0.001 * k]) for k in range(1000)]
    got = decode('truth', datas, layouts(('azimuth',))['truth'], ('azimuth',), CLOCK)
    assert [i for i, _ in got] == list(range(1000))
    assert got[7][1] == ((0.007, -0.007, 1.007, 0.0035),)

"""What the nodes put on and take off the wire per sample, as serialized bytes.

Each decoder returns the stamp [ns] and the numbers a path needs, or None for a
message without them (no 'azimuth' joint, missing arrays): the fixed-offset read
of cdr.Template when the bytes have our layout, rclpy's deserializer otherwise.
Whether the numbers are finite and plausible is the paths' business.
"""
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from .cdr import Template
from .messages import joint_sample, trajectory_sample

JOINT_STATE = Template('joint_state')
TRAJECTORY = Template('trajectory')
REFERENCE = Template('reference')
VECTOR3 = Template('vector3_stamped')
ACCEL = Template('accel_stamped')
WRENCH = Template('wrench_stamped')
CLOCK = Template('clock')


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def joint(data):
    """(stamp ns, position, velocity) of the azimuth joint of a JointState."""
    if JOINT_STATE.matches(data):
        return (JOINT_STATE.stamp_ns(data), *JOINT_STATE.read(data, 'position', 'velocity'))
    msg = deserialize_message(data, JointState)
    sample = joint_sample(msg, check=False)
    return None if sample is None else (_ns(msg.header.stamp), *sample)


def point(data):
    """(stamp ns, position, velocity, acceleration, effort, age ns) of the azimuth point
    of a JointTrajectory (age: time_from_start)."""
    t = TRAJECTORY
    if t.matches(data):
        return (t.stamp_ns(data), *t.read(data, 'position', 'velocity', 'acceleration',
                                          'effort'), t.age_ns(data))
    msg = deserialize_message(data, JointTrajectory)
    sample = trajectory_sample(msg, check=False)
    if sample is None:
        return None
    return (_ns(msg.header.stamp), *sample, _ns(msg.points[0].time_from_start))


def vector(data):
    """(stamp ns, vector.x) of a Vector3Stamped."""
    if VECTOR3.matches(data):
        return VECTOR3.stamp_ns(data), VECTOR3.read(data, 'x')[0]
    msg = deserialize_message(data, Vector3Stamped)
    return _ns(msg.header.stamp), msg.vector.x

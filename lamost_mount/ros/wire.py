"""What the nodes put on and take off the wire per sample, as serialized bytes.

One :class:`Wire` per set of joints (the run's axes, in order). Each decoder
returns the stamp [ns] and, per joint, the numbers a path needs, or None for a
message without them (a joint missing, missing arrays): the fixed-offset read of
cdr.Template when the bytes have our layout, rclpy's deserializer otherwise.
Whether the numbers are finite and plausible is the paths' business.
"""
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from .cdr import Template
from .messages import (ANGULAR_COMPONENT, JOINT, VOLTAGE_COMPONENT, joint_sample,
                       trajectory_sample)


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class Wire:
    """The templates and decoders of the per-sample messages on ``joints``."""

    def __init__(self, joints=(JOINT,)):
        self.joints = tuple(joints)
        self.JOINT_STATE = Template('joint_state', joints)
        self.TRAJECTORY = Template('trajectory', joints)
        self.REFERENCE = Template('reference', joints)
        self.VECTOR3 = Template('vector3_stamped', joints)
        self.ACCEL = Template('accel_stamped', joints)
        self.WRENCH = Template('wrench_stamped', joints)
        self.CLOCK = Template('clock', joints)
        self.volt = tuple(VOLTAGE_COMPONENT[j] for j in joints)
        self.angular = tuple(ANGULAR_COMPONENT[j] for j in joints)

    def joint(self, data):
        """(stamp ns, [(position, velocity) per joint]) of a JointState."""
        t = self.JOINT_STATE
        if t.matches(data):
            return t.stamp_ns(data), t.read_joints(data, 'position', 'velocity')
        msg = deserialize_message(data, JointState)
        samples = [joint_sample(msg, check=False, joint=j) for j in self.joints]
        return None if None in samples else (_ns(msg.header.stamp), samples)

    def point(self, data):
        """(stamp ns, [(position, velocity, acceleration, effort) per joint], age ns)
        of a JointTrajectory's point (age: time_from_start)."""
        t = self.TRAJECTORY
        if t.matches(data):
            return (t.stamp_ns(data), t.read_joints(data, 'position', 'velocity',
                                                    'acceleration', 'effort'), t.age_ns(data))
        msg = deserialize_message(data, JointTrajectory)
        samples = [trajectory_sample(msg, check=False, joint=j) for j in self.joints]
        if None in samples:
            return None
        return _ns(msg.header.stamp), samples, _ns(msg.points[0].time_from_start)

    def vector(self, data):
        """(stamp ns, [voltage per joint]) of a Vector3Stamped (x azimuth, y altitude)."""
        t = self.VECTOR3
        if t.matches(data):
            return t.stamp_ns(data), t.read(data, *self.volt)
        msg = deserialize_message(data, Vector3Stamped)
        return _ns(msg.header.stamp), tuple(getattr(msg.vector, c) for c in self.volt)

    def voltages(self, stamp_ns, volts):
        """The bytes of a Vector3Stamped with one voltage per joint."""
        return self.VECTOR3.pack(stamp_ns, **dict(zip(self.volt, volts)))

    def angular_vector(self, template, stamp_ns, values):
        """The bytes of an AccelStamped / WrenchStamped with one value per joint (the
        angular part, about each axis)."""
        return template.pack(stamp_ns, **dict(zip(self.angular, values)))


#: the single-axis wire of the paper's scenario (joint 'azimuth')
DEFAULT = Wire()

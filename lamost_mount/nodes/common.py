"""Glue shared by the nodes: parameters from the schema, QoS, stamps, diagnostics.

Topic names (remappable with ``--ros-args -r``), all stamped with the time of
the encoder sample they derive from (t_k = k / rate_hz, the plant's /clock):

    /mount/encoder                sensor_msgs/JointState          plant -> observer
    /mount/applied_voltage        geometry_msgs/Vector3Stamped    plant: V over [t_k, t_k+1)
    /mount/drive_voltage          geometry_msgs/Vector3Stamped    controller -> plant
    /mount/observer/state         trajectory_msgs/JointTrajectory observer -> controller
    /mount/observer/acceleration  geometry_msgs/AccelStamped      observer
    /mount/observer/disturbance   geometry_msgs/WrenchStamped     observer
    /mount/reference              trajectory_msgs/JointTrajectory controller
    /mount/truth                  trajectory_msgs/JointTrajectory plant (evaluation only)
    /clock, /diagnostics

A JointTrajectory here holds one point for joint 'azimuth': positions [rad],
velocities [rad/s], accelerations [rad/s^2], effort = disturbance torque at the
motor shaft [N*m]; header.stamp is the time the point is for. On
/mount/observer/state, time_from_start is the age of the estimate (time since
the observer started or restarted it; the controller's watch recovers on it). One message per
hop carries what the next node needs: each remote publish costs 90-150 us in
rclpy here, so the controller waits for one message, not two.
"""
import math
import os
import signal
import sys
import time

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..scenario import ConfigError, Scenario, params_of

JOINT = 'azimuth'

TOPICS = {
    'encoder': '/mount/encoder',
    'applied_voltage': '/mount/applied_voltage',
    'drive_voltage': '/mount/drive_voltage',
    'observer_state': '/mount/observer/state',
    'observer_acceleration': '/mount/observer/acceleration',
    'observer_disturbance': '/mount/observer/disturbance',
    'reference': '/mount/reference',
    'truth': '/mount/truth',
    'clock': '/clock',
    'diagnostics': '/diagnostics',
}

#: documented message type of every topic (README table; checked by the tests)
TOPIC_TYPES = {
    'encoder': 'sensor_msgs/msg/JointState',
    'applied_voltage': 'geometry_msgs/msg/Vector3Stamped',
    'drive_voltage': 'geometry_msgs/msg/Vector3Stamped',
    'observer_state': 'trajectory_msgs/msg/JointTrajectory',
    'observer_acceleration': 'geometry_msgs/msg/AccelStamped',
    'observer_disturbance': 'geometry_msgs/msg/WrenchStamped',
    'reference': 'trajectory_msgs/msg/JointTrajectory',
    'truth': 'trajectory_msgs/msg/JointTrajectory',
    'clock': 'rosgraph_msgs/msg/Clock',
    'diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}

#: data publishers: reliable, keep the last 1000 samples (1 s at 1 kHz) for
#: late-joining transient-local readers (the recorder), so a recorder that
#: matches after the plant started still gets the first samples.
PUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: the nodes' own subscriptions: reliable, volatile (no replay of old samples
#: to a restarted node), shallow: a node that falls behind in realtime works on
#: fresh samples instead of a stale backlog (lockstep never queues more than 1).
DATA_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
#: lockstep subscriptions: nothing may be dropped (a lagging reader, e.g. an
#: observer off the critical path, must not lose a voltage it waits for).
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)


def sub_qos(sc):
    """Subscription QoS of the nodes for the scenario's timing mode."""
    return DATA_QOS if sc.mode == 'realtime' else LOCKSTEP_QOS


#: the recorder: reliable, transient local (gets the publishers' history).
RECORD_QOS = PUB_QOS
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT)
DIAG_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE)


# --------------------------------------------------------------------------- stamps
class SampleClock:
    """Sample index <-> stamp for a fixed rate (integer nanoseconds, exact)."""

    def __init__(self, rate_hz):
        self.rate = float(rate_hz)
        self.ts = 1.0 / self.rate

    def stamp_ns(self, k):
        return int(round(k * 1e9 / self.rate))

    def index(self, stamp):
        """Sample index of a builtin_interfaces/Time stamp."""
        ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        return int(round(ns * self.rate / 1e9))

    def to_msg(self, k, stamp):
        ns = self.stamp_ns(k)
        stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)
        return stamp

    def duration_to_msg(self, k, duration):
        """k sample periods into a builtin_interfaces/Duration (exact ns)."""
        duration.sec, duration.nanosec = divmod(self.stamp_ns(k), 1_000_000_000)
        return duration

    def samples(self, duration):
        """Sample periods in a builtin_interfaces/Duration (nearest integer)."""
        return self.index(duration)


# ----------------------------------------------------------------------- parameters
def descriptor(p, read_only=False):
    """ParameterDescriptor for a schema Param (description, unit, range)."""
    unit = f' [{p.unit}]' if p.unit else ''
    d = ParameterDescriptor(name=p.name, description=f'{p.description}{unit}',
                            additional_constraints=f'{p.range_text()}',
                            read_only=read_only)
    if p.kind is float and p.lo is not None and p.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(p.lo),
                                                     to_value=float(p.hi), step=0.0)]
    elif p.kind is int and p.lo is not None and p.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(p.lo), to_value=int(p.hi), step=1)]
    return d


class ParamBinding:
    """Declares a node's schema parameters and keeps a validated Scenario.

    ``runtime`` names the parameters that may change while running; the others
    are read-only after start-up. Every change is validated with the schema
    (range and cross-constraints) and refused with the key and range named.
    """

    def __init__(self, node, section, runtime=(), on_change=None):
        self.node = node
        self.runtime = set(runtime)
        self.on_change = on_change
        from rclpy.exceptions import (InvalidParameterTypeException,
                                      InvalidParameterValueException)
        values = {}
        for p in params_of(section):
            try:
                node.declare_parameter(p.name, p.default,
                                       descriptor(p, read_only=p.name not in self.runtime))
            except InvalidParameterValueException as exc:
                raise ConfigError(f"parameter '{p.name}' must be {p.range_text()} "
                                  f'({exc})') from None
            except InvalidParameterTypeException as exc:
                hint = ' (write floats with a decimal point)' if p.kind is float else ''
                raise ConfigError(f"parameter '{p.name}' must be {p.range_text()}{hint} "
                                  f'({exc})') from None
            values[p.name] = node.get_parameter(p.name).value
        self.scenario = Scenario(values)     # raises ConfigError at start-up
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, params):
        changes = {p.name: p.value for p in params if p.name in self.scenario.as_dict()}
        for name in changes:
            if name not in self.runtime:
                return SetParametersResult(successful=False,
                                           reason=f"parameter '{name}' is read-only while "
                                                  'running; restart the node to change it')
        try:
            new = self.scenario.replace(**changes)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.scenario = new
        if self.on_change is not None and changes:
            self.on_change(new, changes)
        return SetParametersResult(successful=True)


# ----------------------------------------------------------------------- validation
def finite(*values):
    return all(isinstance(v, float) and math.isfinite(v) for v in values)


def trajectory_msg():
    """A JointTrajectory with one point for the azimuth joint (reused per sample)."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    m = JointTrajectory(joint_names=[JOINT], points=[JointTrajectoryPoint()])
    m.header.frame_id = JOINT
    return m


def set_point(msg, pos, vel, acc, effort=None):
    pt = msg.points[0]
    pt.positions, pt.velocities, pt.accelerations = [pos], [vel], [acc]
    if effort is not None:
        pt.effort = [effort]


def trajectory_sample(msg):
    """(position, velocity, acceleration, effort) of the azimuth point, or None."""
    try:
        i = list(msg.joint_names).index(JOINT)
        pt = msg.points[0]
        vals = (float(pt.positions[i]), float(pt.velocities[i]), float(pt.accelerations[i]),
                float(pt.effort[i]) if len(pt.effort) > i else 0.0)
    except (ValueError, IndexError):
        return None
    return vals if finite(*vals) else None


def joint_sample(msg):
    """(position, velocity) of the azimuth joint in a JointState, or None if invalid."""
    try:
        i = list(msg.name).index(JOINT)
        pos, vel = float(msg.position[i]), float(msg.velocity[i])
    except (ValueError, IndexError):
        return None
    return (pos, vel) if finite(pos, vel) else None


# ----------------------------------------------------------------------- latency
class HopLatency:
    """Per-hop topic latency of one input: DDS received - source timestamp [us],
    over the last 100 000 samples.

    Both stamps come from the middleware's MessageInfo (system clock, the same
    on one host), so this is the publish-to-take latency of that topic."""

    def __init__(self, window=100_000):
        # the last ``window`` samples (bounded memory in long runs: soak test)
        from collections import deque
        self.samples = deque(maxlen=window)

    def add(self, info):
        try:
            dt = (info['received_timestamp'] - info['source_timestamp']) / 1000.0
        except (KeyError, TypeError):
            return
        self.samples.append(dt)

    def summary(self, prefix):
        if not self.samples:
            return {}
        lat = sorted(self.samples)
        return {f'{prefix}_median_us': lat[len(lat) // 2],
                f'{prefix}_p99_us': lat[min(len(lat) - 1, int(0.99 * len(lat)))],
                f'{prefix}_max_us': lat[-1]}


class RateMeter:
    """Events per wall second between two calls of :meth:`rate` (loop rate)."""

    def __init__(self):
        self._mark = None

    def rate(self, count):
        now = time.monotonic()
        last_n, last_t = self._mark if self._mark is not None else (count, now)
        self._mark = (count, now)
        return (count - last_n) / (now - last_t) if now > last_t else 0.0


# ----------------------------------------------------------------------- diagnostics
def diag_status(name, level, message, values):
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    st = DiagnosticStatus(name=name, hardware_id=JOINT, message=message)
    st.level = bytes([level]) if isinstance(level, int) else level
    st.values = [KeyValue(key=k, value=(f'{v:.6g}' if isinstance(v, float) else str(v)))
                 for k, v in values.items()]
    return st


def publish_status(pub, name, level, message, values, stamp):
    """Publish one DiagnosticArray holding this node's status, stamped ``stamp``;
    with the process id (the launcher tells a restarted process from the dead one)."""
    from diagnostic_msgs.msg import DiagnosticArray
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    arr.status = [diag_status(name, level, message, dict(values, pid=os.getpid()))]
    pub.publish(arr)


# ----------------------------------------------------------------------- entry point
#: the launcher puts its process id here; a node whose parent is no longer that
#: process (the launcher was killed) stops as on SIGTERM
PARENT_ENV = 'LAMOST_MOUNT_PARENT_PID'
#: after a stop request the process ends within this time even if the clean
#: shutdown hangs (SIGALRM, whose default action ends the process)
GRACE_S = 1.5
SPIN_TIMEOUT_S = 0.1


class StopRequest:
    """SIGINT, SIGTERM or the launcher's death ask the process to stop.

    The signal handler only sets a flag (taking rclpy's locks inside a handler
    can deadlock with the code it interrupted); the spin loop polls it. The
    first request arms a backstop timer so the process ends within GRACE_S."""

    def __init__(self):
        self.requested = False
        self.why = None
        parent = os.environ.get(PARENT_ENV, '')
        self.parent = int(parent) if parent.isdigit() else None
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum, _frame):
        self.request(signal.Signals(signum).name)

    def request(self, why):
        if not self.requested:
            self.requested = True
            self.why = why
            signal.setitimer(signal.ITIMER_REAL, GRACE_S)

    def poll(self):
        """True once a stop was requested (or the launcher that started us is gone)."""
        if not self.requested and self.parent is not None and os.getppid() != self.parent:
            self.request('parent exited')
        return self.requested


def run_nodes(factories, args=None, name='node'):
    """Init, spin the nodes ``factories()`` make until a stop request, clean shutdown.

    Returns the exit status: 0, or 2 for a refused configuration."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = StopRequest()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    code = 0
    try:
        executor = SingleThreadedExecutor()
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        while not stop.poll() and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
    except ConfigError as exc:
        print(f'[{name}] refused configuration: {exc}', file=sys.stderr, flush=True)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: BLE001
        # a stop request can interrupt a take inside the executor: part of the shutdown
        if not stop.requested:
            raise
    finally:
        stop.request(stop.why or 'end')           # the backstop covers the clean-up too
        for node in nodes:
            try:
                node.close()
            except Exception:  # noqa: BLE001 - best effort at shutdown
                pass
            node.destroy_node()
        rclpy.try_shutdown()
    return code         # the backstop stays armed until the process has ended


def run_node(factory, args=None):
    """``main`` of a node executable: :func:`run_nodes` with one node."""
    return run_nodes([factory], args, factory.__name__)

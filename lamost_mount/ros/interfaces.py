"""The graph's interface table: every topic, once - its name, message type, QoS
profile, who publishes and who subscribes it (with which profile, and when),
units and meaning.

Everything else is derived from it: ``ros/messages.py``'s TOPICS and TOPIC_TYPES,
the table of docs/topics.md (tools/doc_tables.py), the QoS of the readers that are
not nodes of the loop (the launcher's recorder, lamost-mount-topics, the live
view: :func:`reader_qos`), and test/ros/test_interfaces.py, which checks the
running graph against it.

QoS profiles are named as in ros/qos.py; ``sub_qos`` is the nodes' subscription
profile of the run's timing mode (``LOCKSTEP_QOS`` in lockstep, ``DATA_QOS`` in
realtime). Nodes are named as ROS names them: ``plant``, ``observer``,
``controller``, and the launcher's recorder ``lamost_mount_recorder``. The
nodes' parameter services and ``/rosout`` / ``/parameter_events`` are rclpy's
own, the same for every node, and not listed.

No rclpy here: the profiles are resolved by name (:func:`profile`) when a reader
needs one.
"""
from __future__ import annotations

from typing import Any, NamedTuple

RECORDER = 'lamost_mount_recorder'
#: the nodes of the loop (each in the table by its ROS name)
LOOP_NODES = ('plant', 'observer', 'controller')
#: topics every rclpy node has (not part of the graph's interface)
RCLPY_TOPICS = ('/rosout', '/parameter_events')

WITH_RECORD = 'with --record'
#: the drive modes' conditions (drive_mode)
VOLTAGE_DRIVE, CURRENT_DRIVE = 'voltage drive', 'current drive'
RESUMED = 'resumed from its checkpoint'
COMPENSATING = 'realtime with delay compensation'


class Endpoint(NamedTuple):
    """One node's publisher or subscription of a topic."""

    node: str           #: ROS node name
    qos: str            #: QoS profile (ros/qos.py name, or 'sub_qos')
    when: str = ''      #: the condition it exists under ('' always)


class Interface(NamedTuple):
    """One topic of the graph (``kind`` 'topic'; the table has room for services)."""

    key: str                            #: short name in the code (TOPICS[key])
    name: str                           #: ROS name
    type: str                           #: 'pkg/msg/Type'
    qos: str                            #: the publishers' QoS profile
    publishers: tuple[Endpoint, ...]
    subscribers: tuple[Endpoint, ...]
    units: str                          #: the fields and their units
    meaning: str                        #: one line
    kind: str = 'topic'


def _pub(node: str, qos: str, when: str = '') -> Endpoint:
    return Endpoint(node, qos, when)


def _sub(node: str, qos: str = 'sub_qos', when: str = '') -> Endpoint:
    return Endpoint(node, qos, when)


_REC = _sub(RECORDER, 'RECORD_QOS')
_REC_ALL = _sub(RECORDER, 'RECORD_QOS', WITH_RECORD)

TABLE: tuple[Interface, ...] = (
    Interface(
        'encoder', '/mount/encoder', 'sensor_msgs/msg/JointState', 'PUB_QOS',
        (_pub('plant', 'PUB_QOS'),),
        (_sub('observer'), _sub('controller'), _REC_ALL),
        "name ['azimuth'], position θ_m [rad], velocity θ'_m [rad/s], effort Kt·i_m "
        '[N·m, motor shaft: the measured current]',
        'the encoder sample k of each joint (quantized, noisy); the controller takes it '
        'for its observer watch and degraded law'),
    Interface(
        'applied_voltage', '/mount/applied_voltage', 'geometry_msgs/msg/Vector3Stamped',
        'PUB_QOS', (_pub('plant', 'PUB_QOS'),),
        (_sub('observer', when=VOLTAGE_DRIVE), _REC),
        'vector.x: voltage [V] (y: the altitude axis)',
        'the armature voltage over [t_k, t_k+1): the voltage drive\'s command after clamping '
        'and slew limiting; the current drive\'s mean voltage over the sample'),
    Interface(
        'applied_torque', '/mount/applied_torque', 'geometry_msgs/msg/Vector3Stamped',
        'PUB_QOS', (_pub('plant', 'PUB_QOS', CURRENT_DRIVE),),
        (_sub('observer', when=CURRENT_DRIVE), _REC_ALL),
        'vector.x: motor-shaft torque [N·m]',
        'the current drive\'s torque command over [t_k, t_k+1) after clamping at Kt * '
        'current_limit: the estimator\'s input'),
    Interface(
        'drive_voltage', '/mount/drive_voltage', 'geometry_msgs/msg/Vector3Stamped',
        'PUB_QOS', (_pub('controller', 'PUB_QOS', VOLTAGE_DRIVE),),
        (_sub('plant'), _sub('plant', 'RECORD_QOS', f'{RESUMED}, {VOLTAGE_DRIVE}'),
         _sub('observer', when=f'{COMPENSATING}, {VOLTAGE_DRIVE}'), _REC_ALL),
        'vector.x: commanded voltage [V]',
        'the voltage drive\'s command; its stamp is the sample time it acts from (the '
        'plant of a current drive refuses it)'),
    Interface(
        'drive_torque', '/mount/drive_torque', 'geometry_msgs/msg/Vector3Stamped',
        'PUB_QOS', (_pub('controller', 'PUB_QOS', CURRENT_DRIVE),),
        (_sub('plant'), _sub('plant', 'RECORD_QOS', f'{RESUMED}, {CURRENT_DRIVE}'),
         _sub('observer', when=f'{COMPENSATING}, {CURRENT_DRIVE}'), _REC_ALL),
        'vector.x: commanded motor-shaft torque [N·m]',
        'the current drive\'s command; its stamp is the sample time it acts from (the '
        'plant of a voltage drive refuses it)'),
    Interface(
        'observer_state', '/mount/observer/state', 'trajectory_msgs/msg/JointTrajectory',
        'PUB_QOS', (_pub('observer', 'PUB_QOS'),), (_sub('controller'), _REC),
        "one point for 'azimuth': positions θ̂ [rad], velocities θ̂' [rad/s], "
        "accelerations θ̂'' [rad/s²], effort d̂ [N·m, motor shaft], time_from_start: "
        'age [s]',
        'the estimate of sample k; its age is the time since the observer started or '
        'restarted the estimate'),
    Interface(
        'observer_acceleration', '/mount/observer/acceleration',
        'geometry_msgs/msg/AccelStamped', 'PUB_QOS', (_pub('observer', 'PUB_QOS'),),
        (_REC_ALL,), "accel.angular.z: θ̂'' [rad/s²]",
        'the estimated acceleration, for tools; published while a reader is matched'),
    Interface(
        'observer_disturbance', '/mount/observer/disturbance',
        'geometry_msgs/msg/WrenchStamped', 'PUB_QOS', (_pub('observer', 'PUB_QOS'),),
        (_REC_ALL,), 'wrench.torque.z: d̂ [N·m, motor shaft]',
        'the estimated total disturbance, for tools; published while a reader is '
        'matched'),
    Interface(
        'reference', '/mount/reference', 'trajectory_msgs/msg/JointTrajectory', 'PUB_QOS',
        (_pub('controller', 'PUB_QOS'),), (_REC,),
        "positions k(t) [rad], velocities k'(t) [rad/s], accelerations k''(t) [rad/s²]",
        'the reference the controller aimed at; evaluation_batch points per message '
        '(point i: the sample at the stamp + time_from_start)'),
    Interface(
        'trajectory', '/mount/trajectory', 'trajectory_msgs/msg/JointTrajectory', 'DATA_QOS',
        (), (_sub('controller', 'DATA_QOS'), _sub(RECORDER, 'DATA_QOS', WITH_RECORD)),
        'header.stamp: graph time of the start [s] (0: on receipt); joint_names; points: '
        'time_from_start [s], positions: absolute axis angles [rad] (azimuth from north '
        'through east on the cable wrap, altitude above the horizon), optional velocities '
        '[rad/s] and accelerations [rad/s²]',
        "a client's targets for the axes (reference 'trajectory'; docs/trajectory.md): a "
        'stream of points or a table, spliced in at its start'),
    Interface(
        'epoch', '/mount/epoch', 'sensor_msgs/msg/TimeReference', 'LATCHED_QOS',
        (_pub('controller', 'LATCHED_QOS'),), (_sub(RECORDER, 'LATCHED_QOS', WITH_RECORD),),
        'header.stamp 0 (graph time 0); time_ref: its UTC instant (star_start_utc)',
        'the UTC epoch of graph time 0, from which a client computes where a star is: '
        'UTC(t) = time_ref + t'),
    Interface(
        'truth', '/mount/truth', 'trajectory_msgs/msg/JointTrajectory', 'PUB_QOS',
        (_pub('plant', 'PUB_QOS'),),
        (_REC, _sub('controller', when="state source 'truth'")),
        "true θ [rad], θ' [rad/s], θ'' [rad/s²], effort d = (friction + wind)/N + "
        'cogging [N·m, motor shaft]',
        'the plant\'s true state, for evaluation only; evaluation_batch points per '
        'message, as the reference'),
    Interface(
        'clock', '/clock', 'rosgraph_msgs/msg/Clock', 'CLOCK_QOS',
        (_pub('plant', 'CLOCK_QOS'),), (_sub(RECORDER, 'CLOCK_QOS', WITH_RECORD),),
        'clock: t_k [s]',
        'simulated time t_k = k / rate_hz, for tools and nodes with use_sim_time; '
        'published while a reader is matched'),
    Interface(
        'time_reference', '/mount/time_reference', 'sensor_msgs/msg/TimeReference',
        'LATCHED_QOS', (_pub('plant', 'LATCHED_QOS', 'realtime'),),
        (_sub(RECORDER, 'LATCHED_QOS', WITH_RECORD),),
        'header.stamp: graph time t_k [s]; time_ref: the UTC instant sample k is due at',
        "the realtime plant's mapping of graph time to the wall clock (UTC), published at "
        'the start and after every slip of its schedule: UTC(t) = time_ref + (t - stamp)'),
    Interface(
        'diagnostics', '/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'DIAG_QOS',
        tuple(_pub(n, 'DIAG_QOS') for n in LOOP_NODES),
        (_sub(RECORDER, 'DIAG_QOS'),),
        'key/value strings',
        "each node's status at 1 Hz: rates, counts of refused, late and missed inputs, "
        'errors'),
    Interface(
        'start', '/mount/start', 'std_msgs/msg/Empty', 'START_QOS',
        (_pub(RECORDER, 'START_QOS', 'a launched run'),),
        (_sub('plant', 'START_QOS', 'start_gate'),),
        '-',
        "the go of a launched run, once the launcher's recorder has matched every "
        'writer'),
)

#: the condition of the drive operations' interfaces
OPERATED = 'operations'
#: the per-axis services' commands (``/mount/<joint>/<command>``)
AXIS_SERVICES = ('enable', 'stop', 'reset_fault')


def _service(key: str, name: str, type_: str, meaning: str) -> Interface:
    return Interface(key, name, f'std_srvs/srv/{type_}', 'services',
                     (_pub('plant', 'services', OPERATED),), (), 'request: ' + (
                         'data (true enable, false disable)' if type_ == 'SetBool' else
                         'empty') + '; response: success (accepted), message (the reason '
                     "or 'takes effect at sample k')", meaning, 'service')


#: the drive operations (docs/operations.md), with ``operations`` only: a run without
#: them has none of these, so they are kept out of :data:`TABLE` (the loop's graph)
OPERATIONS: tuple[Interface, ...] = (
    Interface(
        'status', '/mount/status', 'diagnostic_msgs/msg/DiagnosticArray', 'STATUS_QOS',
        (_pub('plant', 'STATUS_QOS', OPERATED),), (),
        "per axis: name lamost_mount/drive/<joint>, hardware_id <joint>, message the "
        'state, level OK/WARN/ERROR/STALE, values state, brake, soft_limit, limit_switch, '
        'hard_limit, in_position, settle_s [s], last_fault, last_refusal, sample',
        "the drive's status per axis, on change and at 1 Hz"),
    Interface(
        'plan', '/mount/plan', 'trajectory_msgs/msg/JointTrajectory', 'PLAN_QOS',
        (_pub('plant', 'PLAN_QOS', OPERATED),), (_sub('controller', 'PLAN_QOS', OPERATED),),
        "header.stamp t(k_eff) [s], frame_id 'SEQ ARRIVE CLIENT' (the plan's sequence "
        "number, its profile's end after the start [ns], who commanded it); points: "
        'time_from_start [s], positions [rad, encoder angle], velocities [rad/s], '
        'accelerations [rad/s²]',
        'each plan of the drive (a slew, a hold) as it takes effect: the program the '
        'controller follows'),
    Interface(
        'plan_ack', '/mount/plan/ack', 'std_msgs/msg/UInt64', 'ACK_QOS',
        (_pub('controller', 'ACK_QOS', OPERATED),), (_sub('plant', 'ACK_QOS', OPERATED),),
        'data: the sequence number of the newest plan taken',
        "the controller's acknowledgement: a lockstep plant publishes the encoder sample "
        'a plan takes effect at only once it is acknowledged'),
    Interface(
        'slew', '/mount/slew', 'trajectory_msgs/msg/JointTrajectory', 'COMMAND_QOS',
        (), (_sub('plant', 'COMMAND_QOS', OPERATED),),
        'header.stamp [s] (0: the sample it takes effect at), frame_id the client; points: '
        'time_from_start [s], positions [rad], optional velocities [rad/s], accelerations '
        '[rad/s²] (absolute axis angles, as /mount/trajectory: less each axis\' zero)',
        "a slew onto the target's track (JointTrajectory semantics); refusals on "
        '/mount/status (last_refusal)'),
    Interface(
        'jog', '/mount/jog', 'trajectory_msgs/msg/JointTrajectory', 'COMMAND_QOS',
        (), (_sub('plant', 'COMMAND_QOS', OPERATED),),
        'one joint, one point: velocities[0] [rad/s, load side], time_from_start: the '
        'duration [s]; frame_id the client',
        'a low-speed jog under the drive\'s own velocity loop (leaving a limit)'),
    _service('enable', '/mount/enable', 'SetBool', 'enable (true) or disable (false) every '
             'axis'),
    _service('stop', '/mount/stop', 'Trigger', 'quick stop of every axis, from any client'),
    _service('reset_fault', '/mount/reset_fault', 'Trigger', 'leave a latched fault'),
    _service('take_control', '/mount/take_control', 'Trigger', 'become the commander'),
    _service('release_control', '/mount/release_control', 'Trigger', 'give control up'),
    _service('axis_enable', '/mount/<joint>/enable', 'SetBool', 'enable or disable one axis'),
    _service('axis_stop', '/mount/<joint>/stop', 'Trigger', 'quick stop of one axis'),
    _service('axis_reset_fault', '/mount/<joint>/reset_fault', 'Trigger',
             "leave one axis' latched fault"),
)
OPS = {i.key: i.name for i in OPERATIONS}


BY_KEY = {i.key: i for i in TABLE}
#: the topics a client publishes into the graph (no node of the graph does)
CLIENT_INPUTS = ('trajectory',)
#: drive_mode -> the key of its command topic (controller -> plant) and of its input
#: topic (plant -> observer: what the drive applies over each sample)
COMMAND = {'voltage': 'drive_voltage', 'current': 'drive_torque'}
INPUT = {'voltage': 'applied_voltage', 'current': 'applied_torque'}
DRIVE_CONDITION = {'voltage': VOLTAGE_DRIVE, 'current': CURRENT_DRIVE}


def unpublished(drive_mode: str, mode: str = 'lockstep') -> tuple[str, ...]:
    """The keys of the topics nothing of the graph publishes with this drive mode and
    timing mode: a client's input (no publisher in the graph), and those every
    publisher of which exists only with the other drive mode or the other timing mode."""
    from ..core.config.schema import SCHEMA
    others = {c for m, c in DRIVE_CONDITION.items() if m != drive_mode}
    others |= {t for t in SCHEMA['mode'].choices if t != mode}
    return tuple(i.key for i in TABLE if i.key in CLIENT_INPUTS
                 or all(e.when in others for e in i.publishers))


BY_NAME = {i.name: i for i in TABLE}


def profile(name: str, mode: str = 'lockstep') -> Any:
    """The rclpy QoSProfile of a profile name of the table (``sub_qos``: the nodes'
    subscription profile in timing mode ``mode``)."""
    from . import qos
    return qos.mode_sub_qos(mode) if name == 'sub_qos' else qos.PROFILES[name]


def reader_qos(topic: str, publishers: Any = (), *, depth: int | None = None,
               replay: bool = True, reliable: bool = True) -> Any:
    """The QoS of a reader of ``topic`` that is not a node of the loop (the recorder,
    a tool), matching every writer: the table's publisher profile (for a topic not
    in the table: reliable and transient-local), lowered to what every publisher in
    ``publishers`` (get_publishers_info_by_topic) offers - a reliable reader does
    not match a best-effort writer, a transient-local reader not a volatile one -
    so a transient-local writer's history is delivered when every writer keeps one.
    ``replay=False``: volatile (no history asked for); ``reliable=False``: best
    effort (no acknowledgements, no resends); ``depth``: the reader's history depth
    (default the profile's; 10 for a topic not in the table)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    known = BY_NAME.get(topic)
    base = profile(known.qos) if known is not None else None
    rel = base.reliability if base is not None else ReliabilityPolicy.RELIABLE
    dur = base.durability if base is not None else DurabilityPolicy.TRANSIENT_LOCAL
    infos = list(publishers)
    if not reliable or any(i.qos_profile.reliability != ReliabilityPolicy.RELIABLE
                           for i in infos) or (known is None and not infos):
        rel = ReliabilityPolicy.BEST_EFFORT
    if not replay or any(i.qos_profile.durability != DurabilityPolicy.TRANSIENT_LOCAL
                         for i in infos) or (known is None and not infos):
        dur = DurabilityPolicy.VOLATILE
    if depth is None:
        depth = base.depth if base is not None else 10
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=rel,
                      durability=dur)


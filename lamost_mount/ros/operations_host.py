"""The drive operations in the plant node (``operations``): one core Operations over
the node's drive paths, its services and topics, its status and plans.

Per sample k the plant calls :meth:`OperationsHost.begin` right after measuring the
encoder sample k and before publishing it: ``Operations.begin_sample`` applies the
commands due at k, supervises the axes and returns the plans that take effect at
k; they go out on /mount/plan first. Each drive path's ``apply`` asks its axis'
supervisor what the motor gets (core/loop/drive.py, :func:`operate`).

The ack protocol (lockstep determinism): each plan carries its sequence number n
(1, 2, ...); the controller acknowledges on /mount/plan/ack with the newest n it
has added to its programs. While a publisher of /mount/plan/ack is matched, a
lockstep plant holds encoder sample k back until every plan due at k is
acknowledged (:attr:`waiting`); an external controller that publishes no ack is not
waited for (it gets the plan before the encoder sample on the same reliable
connection order, not guaranteed across topics). In realtime nothing waits: a plan
that reaches the controller after its sample takes effect on arrival (the
controller counts it: late_plans).

Commands never block the servo thread: a service callback or a /mount/slew message
only submits (validation, the queue) and answers; the command takes effect at its
sample k_eff (in the response: 'takes effect at sample k'). Services are served
between samples every runtime.SERVICES_S (50 ms): that is the response's latency,
not the command's - k_eff is fixed at the submission.

Clients: DDS here has no authentication and rclpy 7.1.5 hands the node neither a
service request's writer GUID nor a message's publisher GID, so a client is a name
it gives: header.frame_id of /mount/slew and /mount/jog, 'ros' when empty; every
service call is the client 'ros'. The holder check therefore keeps honest clients
from interfering; it is no protection against a hostile one (the graph's default
is localhost-only: only processes on this machine reach it).
"""
from __future__ import annotations

import json
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.qos import qos_profile_services_default
from rclpy.service_introspection import ServiceIntrospectionState
from std_msgs.msg import UInt64
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from ..core.loop.drive import operate
from ..core.operations.commands import Command
from ..core.operations.drive_states import OPERATION_ENABLED
from ..core.operations.status import KEYS, STALE
from ..core.track.params import axis_zero
from .interfaces import AXIS_SERVICES, OPS
from .operations_wire import ROS_CLIENT, jog_command, plan_message, slew_command
from .qos import ACK_QOS, COMMAND_QOS, PLAN_QOS, STATUS_QOS

#: the submissions the plant's /diagnostics carry (the newest)
LOG_KEPT = 500


class OperationsHost:
    """The plant's operations (module doc)."""

    def __init__(self, node: Any) -> None:
        self.node = node
        self.ops = operate(node.sc, node.drives)
        self.axes = self.ops.axes
        self.plans_out = 0                   # plans published (the newest sequence number)
        self.acked = 0                       # the newest the controller acknowledged
        self.waiting = False                 # lockstep: an encoder sample held back
        self.late_acks = 0
        self.pub_status = node.create_publisher(DiagnosticArray, OPS['status'], STATUS_QOS)
        self.pub_plan = node.create_publisher(JointTrajectory, OPS['plan'], PLAN_QOS)
        self.sub_ack = node.create_subscription(UInt64, OPS['plan_ack'], self._on_ack,
                                                ACK_QOS)
        # slews come in absolute angles: less each axis' zero, the encoder angle
        zeros = {s.axis: axis_zero(s) for s in node.sc.axis_scenarios()}
        node.create_subscription(JointTrajectory, OPS['slew'],
                                 lambda m: self.submit(slew_command(m, zeros)), COMMAND_QOS)
        node.create_subscription(JointTrajectory, OPS['jog'],
                                 lambda m: self.submit(jog_command(m)), COMMAND_QOS)
        self.services = self._services()
        self.msg = self._status_message()
        node.create_timer(1.0, self.publish_status, clock=Clock(clock_type=ClockType.STEADY_TIME))

    # ------------------------------------------------------------------ commands
    def _services(self) -> list[Any]:
        node, made = self.node, []
        for axis, prefix in [(None, '/mount')] + [(a, f'/mount/{a}') for a in self.axes]:
            for name in AXIS_SERVICES if axis else AXIS_SERVICES + ('take_control',
                                                                    'release_control'):
                kind = SetBool if name == 'enable' else Trigger
                srv = node.create_service(kind, f'{prefix}/{name}', self._callback(name, axis))
                # every call and answer on <service>/_service_event (recorders, replay)
                srv.configure_introspection(node.get_clock(), qos_profile_services_default,
                                            ServiceIntrospectionState.CONTENTS)
                made.append(srv)
        return made

    def _callback(self, name: str, axis: str | None) -> Any:
        def serve(request: Any, response: Any) -> Any:
            command = name if name != 'enable' or request.data else 'disable'
            verdict = self.submit(Command(command, axis, ROS_CLIENT))
            response.success = verdict.accepted
            response.message = verdict.reason if not verdict.accepted else \
                f'takes effect at sample {verdict.k_eff}'
            return response
        return serve

    def submit(self, command: Command) -> Any:
        """Validate and queue (Operations.submit); a refusal is logged as a warning and
        shows on the status."""
        verdict = self.ops.submit(command)
        if not verdict.accepted:
            self.node.get_logger().warn(f'refused {command.name} from {command.client!r}: '
                                        f'{verdict.reason}')
        return verdict

    # ------------------------------------------------------------------ per sample
    def begin(self, k: int, samples: list[Any]) -> bool:
        """Sample k measured (``samples`` per axis): the commands due, the supervisors,
        the plans out, the status if it changed. True if the encoder sample may go out
        now (False: held back for the controller's ack, lockstep only)."""
        plans = self.ops.begin_sample(k, [s.position for s in samples],
                                      [s.velocity for s in samples])
        for plan in plans:
            self.plans_out += 1
            self.pub_plan.publish(plan_message(plan, self.plans_out))
        if self.ops.changed:
            self.node.later.append(self.publish_status)
        self.waiting = bool(plans) and self.node.chain and not self.acknowledged()
        return not self.waiting

    def acknowledged(self) -> bool:
        """Every plan published is acknowledged, or nobody acknowledges."""
        return self.acked >= self.plans_out or self.node.count_publishers(OPS['plan_ack']) < 1

    def _on_ack(self, msg: UInt64) -> None:
        self.acked = max(self.acked, int(msg.data))
        self.recheck()

    def recheck(self) -> None:
        """An encoder sample held back goes out once the ack came (or its publisher left)."""
        if self.waiting and self.acknowledged():
            self.waiting = False
            self.node.pacing.release()

    # ------------------------------------------------------------------ status
    def _status_message(self) -> DiagnosticArray:
        msg = DiagnosticArray()
        for axis in self.axes:
            st = DiagnosticStatus(name=f'lamost_mount/drive/{axis}', hardware_id=axis)
            st.values = [KeyValue(key=key, value='') for key in KEYS]
            msg.status.append(st)
        return msg

    def publish_status(self) -> None:
        """/mount/status: one DiagnosticStatus per axis (the message is reused)."""
        node, msg = self.node, self.msg
        silent = not node.started or node.finished
        for st, rec in zip(msg.status, self.ops.status()):
            st.level = bytes([STALE if silent else rec.level])
            st.message = rec.message
            for kv, (_, value) in zip(st.values, rec.values()):
                kv.value = value
        node.sclock.to_msg(max(node.drive.k, 0), msg.header.stamp)
        self.pub_status.publish(msg)

    def report(self) -> dict[str, Any]:
        """Figures for the plant's /diagnostics; the run's record (the launcher's
        report) reads the JSON ones: per axis its slews [k_eff, t_start, t_arrive,
        settle_s (encoder)], the samples it left operation_enabled at, its final state
        and brake; the operations log (the newest LOG_KEPT submissions: k submitted,
        k_eff, client, command, axis, accepted, reason)."""
        ops, sups = self.ops, self.ops.supervisors
        slews = {a: [[r.k_eff, r.t_start, r.t_arrive, r.settle_s] for r in ops.slews(a)]
                 for a in self.axes}
        leaves = {a: [t.k for t in s.states.history if t.old == OPERATION_ENABLED]
                  for a, s in zip(self.axes, sups)}
        final = {a: [s.states.state, s.flags.brake] for a, s in zip(self.axes, sups)}
        log = [[e.k_submitted, e.k_eff, e.client, e.command.name, e.command.axis,
                e.verdict.accepted, e.verdict.reason] for e in ops.log[-LOG_KEPT:]]
        return dict(operations_holder=ops.holder or '', plans=self.plans_out,
                    plans_acknowledged=self.acked, operations_submissions=len(ops.log),
                    operations_slews=json.dumps(slews), operations_leaves=json.dumps(leaves),
                    operations_final=json.dumps(final), operations_log=json.dumps(log))

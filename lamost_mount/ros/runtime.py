"""The one runner every node process uses (a single node, or several composed).

A wait set over the subscriptions, services and timers of the process's nodes,
built once and rebuilt only when a node adds or removes one; each wake-up takes
what is ready and calls its callback directly - no Task, future or callback
group per message (rclpy's executors cost 250-1100 us per message here, this
loop ~200 us: docs/decisions.md). A node may also have an absolute deadline
(``deadline_ns()`` / ``on_deadline()``, the realtime plant's tick): the wait
ends there, and a message that arrives before it is taken at once.

Shutdown: SIGINT, SIGTERM or the launcher's death set a flag (:class:`StopRequest`)
that the loop polls at least every ``MAX_WAIT_S``; the first request arms a
backstop so the process ends within ``GRACE_S`` even if the clean-up hangs.
"""
import os
import signal
import sys
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

from ..core.config import ConfigError

#: the launcher puts its process id here; a node whose parent is no longer that
#: process (the launcher was killed) stops as on SIGTERM
PARENT_ENV = 'LAMOST_MOUNT_PARENT_PID'
#: after a stop request the process ends within this time even if the clean
#: shutdown hangs (SIGALRM, whose default action ends the process)
GRACE_S = 1.5
MAX_WAIT_S = 0.1
TAKE_AT_ONCE = 16


class StopRequest:
    """SIGINT, SIGTERM or the launcher's death ask the process to stop.

    The signal handler only sets a flag (taking rclpy's locks inside a handler
    can deadlock with the code it interrupted); the loop polls it."""

    def __init__(self, handle_signals=True):
        self.requested = False
        self.why = None
        parent = os.environ.get(PARENT_ENV, '')
        self.parent = int(parent) if parent.isdigit() else None
        if handle_signals:
            for sig in (signal.SIGINT, signal.SIGTERM):
                signal.signal(sig, self._on_signal)

    def _on_signal(self, signum, _frame):
        self.request(signal.Signals(signum).name)

    def request(self, why, backstop=True):
        if not self.requested:
            self.requested = True
            self.why = why
            if backstop:
                signal.setitimer(signal.ITIMER_REAL, GRACE_S)

    def poll(self):
        """True once a stop was requested (or the launcher that started us is gone)."""
        if not self.requested and self.parent is not None and os.getppid() != self.parent:
            self.request('parent exited')
        return self.requested


class Runtime:
    """Waits on the entities of some nodes and runs their callbacks, one thread."""

    def __init__(self, nodes, context):
        self.nodes = list(nodes)
        self.context = context
        self._shape = None
        self._ws = None
        self._subs, self._timers, self._services = [], [], []

    def _refresh(self):
        """(Re)build the wait set when the nodes' entities changed."""
        shape = tuple((len(n._subscriptions), len(n._timers), len(n._services))
                      for n in self.nodes)
        if shape == self._shape:
            return
        self._shape = shape
        self._subs = [s for n in self.nodes for s in n.subscriptions]
        self._timers = [t for n in self.nodes for t in n.timers]
        self._services = [s for n in self.nodes for s in n.services]
        self._ws = _rclpy.WaitSet(len(self._subs), 0, len(self._timers), 0,
                                  len(self._services), 0, self.context.handle)

    def _timeout_ns(self, max_wait_s):
        limit = int(max_wait_s * 1e9)
        deadlines = [d for d in (getattr(n, 'deadline_ns', lambda: None)()
                                 for n in self.nodes) if d is not None]
        if deadlines:
            limit = min(limit, max(0, min(deadlines) - time.monotonic_ns()))
        return limit

    def spin_once(self, max_wait_s=MAX_WAIT_S):
        """Wait for work (at most max_wait_s or until a node's deadline), do it."""
        self._refresh()
        ws = self._ws
        ws.clear_entities()
        for s in self._subs:
            ws.add_subscription(s.handle)
        for t in self._timers:
            ws.add_timer(t.handle)
        for s in self._services:
            ws.add_service(s.handle)
        ws.wait(self._timeout_ns(max_wait_s))
        for i, sub in enumerate(self._subs):
            if ws.is_ready('subscription', i):
                self._take(sub)
        for i, tmr in enumerate(self._timers):
            if ws.is_ready('timer', i) and tmr.handle.is_timer_ready():
                tmr.handle.call_timer()
                tmr.callback()
        for i, srv in enumerate(self._services):
            if ws.is_ready('service', i):
                self._serve(srv)
        now = time.monotonic_ns()
        for node in self.nodes:
            due = getattr(node, 'deadline_ns', lambda: None)()
            if due is not None and now >= due:
                node.on_deadline()

    @staticmethod
    def _take(sub, most=TAKE_AT_ONCE):
        """Take what is queued (at most ``most``: a flood must not hold back a deadline)."""
        plain = sub._callback_type is Subscription.CallbackType.MessageOnly
        for _ in range(most):
            msg_info = sub.handle.take_message(sub.msg_type, sub.raw)
            if msg_info is None:
                return
            if plain:
                sub.callback(msg_info[0])
            else:
                sub.callback(*msg_info)

    @staticmethod
    def _serve(srv):
        request, header = srv.handle.service_take_request(srv.srv_type.Request)
        if header is not None:
            srv.send_response(srv.callback(request, srv.srv_type.Response()), header)

    def spin(self, stop):
        """Until a stop request or the context's shutdown."""
        while not stop.poll() and self.context.ok():
            self.spin_once()


def run_nodes(factories, args=None, name='node'):
    """``main`` of a node process: init, spin the nodes ``factories()`` make until a
    stop request, clean shutdown. Returns 0, or 2 for a refused configuration."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = StopRequest()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    code = 0
    try:
        for factory in factories:
            nodes.append(factory())
        Runtime(nodes, rclpy.get_default_context()).spin(stop)
    except ConfigError as exc:
        print(f'[{name}] refused configuration: {exc}', file=sys.stderr, flush=True)
        code = 2
    except KeyboardInterrupt:
        pass
    except Exception:  # noqa: BLE001
        # a stop request can interrupt a take: that is part of the shutdown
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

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
import faulthandler
import gc
import os
import signal
import sys
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

from ..core.config import ConfigError
from ..core.loop.warm import warm_paths
from . import scheduling

#: the launcher puts its process id here; a node whose parent is no longer that
#: process (the launcher was killed) stops as on SIGTERM
PARENT_ENV = 'LAMOST_MOUNT_PARENT_PID'
#: after a stop request the process ends within this time even if the clean
#: shutdown hangs (SIGALRM, whose default action ends the process); a clean-up
#: still running SLOW_S after the request dumps every thread's stack to stderr
GRACE_S = 1.8
SLOW_S = 1.2
MAX_WAIT_S = 0.1
TAKE_AT_ONCE = 16
SERVICES_S = 0.05     # parameter services are served this often
#: deferred work runs once this much is queued even while messages keep coming
#: (a lockstep ring inside one process always has one queued)
LATER_BACKLOG = 32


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
            self.at = time.monotonic()
            if backstop:
                signal.setitimer(signal.ITIMER_REAL, GRACE_S)
                faulthandler.dump_traceback_later(SLOW_S, exit=False)

    def poll(self):
        """True once a stop was requested (or the launcher that started us is gone)."""
        if not self.requested and self.parent is not None and os.getppid() != self.parent:
            self.request('parent exited')
        return self.requested


def take_all(sub, most=TAKE_AT_ONCE):
    """Take what is queued on a subscription and call its callback for each (at most
    ``most``: a flood must not hold back a deadline); returns how many. A node takes
    its *passive* subscriptions (``passive_subscriptions``: not in the wait set,
    they never wake the process) this way when it needs them."""
    plain = sub._callback_type is Subscription.CallbackType.MessageOnly
    for n in range(most):
        msg_info = sub.handle.take_message(sub.msg_type, sub.raw)
        if msg_info is None:
            return n
        if plain:
            sub.callback(msg_info[0])
        else:
            sub.callback(*msg_info)
    return most


class Runtime:
    """Runs the callbacks of some nodes, one thread (see the module doc).

    Each round: take what is already queued on the subscriptions whose topic a
    node of this process publishes (no wait: an intra-process message is taken
    at once), with ``poll_all`` on all of them (lockstep: the loop is a chain,
    the next message often comes while a callback runs). In realtime polling
    the others would mostly find nothing, and an empty take costs about a
    quarter of a wait: what came from another process while a callback ran ends
    the next wait at once. If nothing was taken, run the nodes' deferred
    work (``node.later``: callables a node queues behind its critical output;
    also when LATER_BACKLOG of them are queued, so a process that is never idle
    still publishes them); only then wait on the wait set until a message, a
    timer or the next deadline. Parameter services are served from a second
    wait set every SERVICES_S (their latency does not matter, their cost in
    every wait does)."""

    def __init__(self, nodes, context, take_at_once=TAKE_AT_ONCE, busy_poll=False,
                 guard=None, poll_all=False):
        self.nodes = list(nodes)
        self.poll_all = poll_all
        #: scheduling.FifoGuard: SCHED_FIFO only while the loop keeps up
        self.guard = guard
        self.context = context
        self.take_at_once = take_at_once
        #: poll the wait set without sleeping (ros/scheduling.py: busy polling)
        self.busy_poll = busy_poll
        self._stale = True
        self._ws = self._ws_services = None
        self._subs, self._timers, self._services = [], [], []
        self._polled = []
        self._services_at = 0
        # the nodes with deadlines and with deferred work, looked up once
        self._deadline_nodes = [n for n in self.nodes if hasattr(n, 'deadline_ns')]
        self._later_nodes = [n for n in self.nodes if hasattr(n, 'later')]
        for node in self.nodes:
            # rclpy tells a node's executor of every entity the node creates or
            # destroys (Node._wake_executor): this runtime stands in for one
            node.executor = self

    # the part of rclpy's Executor interface a Node uses (Node.executor)
    def add_node(self, node):
        return True

    def remove_node(self, node):
        pass

    def wake(self):
        """A node created or destroyed an entity: rebuild the wait sets before the
        next round."""
        self._stale = True

    def _refresh(self):
        """(Re)build the wait sets when the nodes' entities changed."""
        if not self._stale:
            return
        self._stale = False
        self._subs = [s for n in self.nodes for s in n.subscriptions
                      if s not in getattr(n, 'passive_subscriptions', ())]
        published = {p.topic_name for n in self.nodes for p in n.publishers}
        self._polled = [s for s in self._subs if self.poll_all or s.topic_name in published]
        self._timers = [t for n in self.nodes for t in n.timers]
        self._services = [s for n in self.nodes for s in n.services]
        self._ws = _rclpy.WaitSet(len(self._subs), 0, len(self._timers), 0, 0, 0,
                                  self.context.handle)
        self._ws_services = _rclpy.WaitSet(0, 0, 0, 0, len(self._services), 0,
                                           self.context.handle)

    def _deadlines(self):
        return [d for d in (n.deadline_ns() for n in self._deadline_nodes) if d is not None]

    def _poll(self):
        """Take what is queued on the polled subscriptions, without waiting; True if
        anything was."""
        took = 0
        for sub in self._polled:
            took += take_all(sub, self.take_at_once)
        return took > 0

    def _run_later(self, backlog_only=False):
        """The nodes' deferred work (with ``backlog_only``, only that of nodes with at
        least LATER_BACKLOG queued); True if there was some."""
        ran = False
        for node in self._later_nodes:
            later = node.later
            if backlog_only and len(later) < LATER_BACKLOG:
                continue
            while later:
                later.pop(0)()
                ran = True
        return ran

    def spin_once(self, max_wait_s=MAX_WAIT_S):
        """One round (see the class doc): at most max_wait_s or until a deadline."""
        self._refresh()
        busy = self._poll()
        if not (self._run_later(backlog_only=busy) or busy):
            self._wait(max_wait_s)
        now = time.monotonic_ns()
        for node in self._deadline_nodes:
            due = node.deadline_ns()
            if due is not None and now >= due:
                node.on_deadline()
        if now >= self._services_at:
            self._serve_all()
            self._services_at = now + int(SERVICES_S * 1e9)
            if self.guard is not None:
                self.guard.check()

    def _wait(self, max_wait_s):
        timeout = 0 if self.busy_poll else int(max_wait_s * 1e9)
        deadlines = self._deadlines()
        if deadlines:
            timeout = min(timeout, max(0, min(deadlines) - time.monotonic_ns()))
        if not (self._subs or self._timers):     # rcl refuses an empty wait set
            time.sleep(timeout / 1e9)
            return
        ws = self._ws
        ws.clear_entities()
        for s in self._subs:
            ws.add_subscription(s.handle)
        for t in self._timers:
            ws.add_timer(t.handle)
        ws.wait(timeout)
        for i, sub in enumerate(self._subs):
            if ws.is_ready('subscription', i):
                take_all(sub, self.take_at_once)
        for i, tmr in enumerate(self._timers):
            if ws.is_ready('timer', i) and tmr.handle.is_timer_ready():
                tmr.handle.call_timer()
                tmr.callback()

    def _serve_all(self):
        if not self._services:
            return
        ws = self._ws_services
        ws.clear_entities()
        for s in self._services:
            ws.add_service(s.handle)
        ws.wait(0)
        for i, srv in enumerate(self._services):
            if ws.is_ready('service', i):
                self._serve(srv)

    @staticmethod
    def _serve(srv):
        request, header = srv.handle.service_take_request(srv.srv_type.Request)
        if header is not None:
            srv.send_response(srv.callback(request, srv.srv_type.Response()), header)

    def spin(self, stop, batch_s=0.0):
        """Until a stop request or the context's shutdown; with ``batch_s`` > 0 it takes
        what came in batches, sleeping that long in between (a reader off the loop's
        critical path: it must not compete for the CPU on every message)."""
        while not stop.poll() and self.context.ok():
            self.spin_once()
            if batch_s:
                time.sleep(batch_s)


def run_nodes(factories, args=None, name='node'):
    """``main`` of a node process: init, spin the nodes ``factories()`` make until a
    stop request, clean shutdown. Returns 0, or 2 for a refused configuration."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    stop = StopRequest()
    applied = scheduling.apply(name)       # before rclpy's threads: they inherit it
    warm_paths()                           # kernels loaded before the node joins the graph
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    code = 0
    try:
        for factory in factories:
            nodes.append(factory())
        # what start-up built lives as long as the process: out of the collector's
        # sight, so that a full collection does not stall the loop (~0.1 s here)
        gc.freeze()
        lockstep = any(getattr(getattr(n, 'sc', None), 'mode', None) == 'lockstep'
                       for n in nodes)
        Runtime(nodes, rclpy.get_default_context(),
                busy_poll=applied['busy_poll'] == 'on',
                guard=scheduling.FifoGuard(name), poll_all=lockstep).spin(stop)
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
        left = time.monotonic()
        for node in nodes:
            try:
                node.close()
            except Exception:  # noqa: BLE001 - best effort at shutdown
                pass
            node.destroy_node()
        rclpy.try_shutdown()
        print(f'[{name}] stopped ({stop.why}): loop left {left - stop.at:.3f} s after the '
              f'request, clean-up {time.monotonic() - left:.3f} s', file=sys.stderr,
              flush=True)
    return code         # the backstop stays armed until the process has ended


def run_node(factory, args=None):
    """``main`` of a node executable: :func:`run_nodes` with one node."""
    return run_nodes([factory], args, factory.__name__)

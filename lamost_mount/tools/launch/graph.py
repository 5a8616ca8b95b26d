"""A run of the node graph: start, supervise, drain, stop; its record and metrics.

:class:`GraphRun` starts the processes of a layout (tools/launch/layout.py) with
one parameter file, on an isolated ROS_DOMAIN_ID (unless one is given) with
localhost-only discovery (unless ROS_AUTOMATIC_DISCOVERY_RANGE is set), records
the evaluation topics in-process (tools/launch/recording.py), supervises the run
(tools/launch/supervision.py: restarts a dead node; tools/launch/faults.py: the
injected kills), stops at the end or on a stop request, stops every node and
leaves a :class:`RunRecord`; tools/launch/report.py turns it into the metrics.
:func:`run_graph` does all of it.

This module is the launcher's interface: the names other modules and the tests
use are importable from here.
"""
import os
import random
import signal
import sys
import tempfile
import threading
import time

from ...core.config import to_param_file
from ...core.loop.warm import warm_in_subprocess
from ...ros.interfaces import unpublished
from ...ros.scheduling import CPU_LATENCY_ENV, CpuLatency, parse_cpu_latency, parse_sched
from ..cli import DDS_PROFILE_ENV, dds_environment
from .faults import FaultPlan
from .layout import (DEFAULT_CPU_LATENCY_US, DEFAULT_FIFO, LAYOUTS, NODES, choose_layout,
                     fifo_permitted, layout_processes, node_command, plan_scheduling)
from ...core.operations.targets import operated_scenario
from .bag_writer import BagWriter
from .recording import Recording
from .report import report
from .run_record import RunRecord, frozen
from .supervision import Graph, Restarts

__all__ = ['DEFAULT_CPU_LATENCY_US', 'DEFAULT_FIFO', 'LAYOUTS', 'NODES', 'STOP', 'Graph',
           'GraphError', 'GraphRun', 'RunRecord', 'fifo_permitted', 'node_command',
           'pick_domain_id', 'run_graph', 'stop_on_signals']

DISCOVERY_TIMEOUT_S = 30.0
POLL_S = 0.05
#: set by SIGINT / SIGTERM (stop_on_signals): the run in progress ends cleanly
STOP = threading.Event()


class GraphError(RuntimeError):
    """The graph did not come up (a node died or discovery timed out)."""


def stop_on_signals():
    """SIGINT and SIGTERM end the run in progress: its nodes are stopped and what
    was measured is reported (GraphRun polls STOP; the handler only sets it)."""
    def handler(_signum, _frame):
        STOP.set()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)


def pick_domain_id(given):
    env = os.environ.get('ROS_DOMAIN_ID')
    if given is not None or env not in (None, ''):
        return int(given if given is not None else env)
    return random.SystemRandom().randint(1, 101)


#: how long the launcher waits for each node's status after the plant finished (they
#: come at 1 Hz; a host's stalls of the nodes or of the recorder delay them)
FINAL_STATUS_S = 3.0


class GraphRun:
    """One run of the node graph on scenario ``sc``: start(), poll() until it returns
    False, drain(), stop(), then record() (the RunRecord) or result() (the metrics).

    ``faults``: (node, simulated time [s]) pairs: SIGKILL the node then.
    ``respawn``: restart a dead node and go on. ``monitor(graph, recorder)``:
    called every POLL_S while the run goes on. ``node_prefix``: {node: argv prefix}
    to start a node elsewhere (another network namespace in the multi-host test).
    ``reference_obj``: the scenario's reference of each axis (a list, in order) when
    the caller has it already (a star track: computing it again costs seconds);
    the score takes the samples the controller did not publish (it was dead) from
    it. ``targets``: each axis' true target, the truth also scored against it."""

    def __init__(self, sc, domain_id=None, progress=True, timeout_s=None, log_dir=None,
                 layout=None, container=False, record=None, plot=None, faults=(),
                 respawn=True, monitor=None, node_prefix=None, scheduling=None,
                 external=None, reference_obj=None, busy_poll=None,
                 cpu_latency_us=DEFAULT_CPU_LATENCY_US, sched='auto', record_options=None,
                 targets=None):
        sched = parse_sched('none' if sched is None else sched)
        sc = operated_scenario(sc)               # where an operated run starts, as offline
        self.layout = choose_layout(sc, layout, container, faults, external)
        self.external = dict(external or {})     # {node: argv}: the user's own nodes
        self.processes = layout_processes(self.layout, self.external)
        self.faults = FaultPlan(faults, self.processes, self.layout)
        self.sc, self.progress = sc, progress
        self.reference_obj, self.targets = reference_obj, targets
        self.record_path, self.plot, self.monitor = record, plot, monitor
        #: the recording, written as the run goes (--record; ValueError on bad options)
        self.sink = (None if record is None
                     else BagWriter(record, **dict(record_options or {})))
        self.record_files = ()
        #: {process or '*': {env var: value}}, and the busy-polling processes
        self.scheduling, self.busy_poll = plan_scheduling(
            sc, self.layout, self.processes, scheduling, sched, busy_poll)
        self.cpu_latency_us = parse_cpu_latency('none' if cpu_latency_us is None
                                                else str(cpu_latency_us))
        self.cpu_latency = CpuLatency()
        self.node_prefix = node_prefix
        self.domain = pick_domain_id(domain_id)
        self.n_steps = sc.n_steps
        self.timeout_s = timeout_s if timeout_s is not None else 60.0 + sc.duration_s * (
            20.0 if sc.mode == 'lockstep' else 1.5)
        self.own_logs = log_dir is None
        self.log_dir = log_dir or tempfile.mkdtemp(prefix='lamost_mount_')
        self.checkpoint = os.path.join(self.log_dir, 'plant.ckpt')
        self.restarts = Restarts(self.processes, respawn and self.layout != 'container',
                                 self.checkpoint)
        self.failure = None
        self.interrupted = False
        self.graph = self.recording = None
        self.marks = {}                  # wall-clock marks (s since the start)
        self.cpu_from = self.cpu_to = None
        self.cpu, self.exit_codes = {}, {}

    # ------------------------------------------------------------------ start
    def _environment(self):
        env = dds_environment(dict(os.environ))
        env['ROS_DOMAIN_ID'] = str(self.domain)
        env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '1')
        for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', DDS_PROFILE_ENV):
            if key in env:
                os.environ[key] = env[key]       # the recorder joins the same graph
        return env

    def _params_file(self):
        for stale in (self.checkpoint, self.checkpoint + '.tmp'):   # never resume those
            if os.path.exists(stale):
                os.unlink(stale)
        path = os.path.join(self.log_dir, 'params.yaml')
        sc = self.sc.replace(start_gate=True)      # go when the recorder is matched
        if self.restarts.respawn:
            sc = sc.replace(checkpoint_file=self.checkpoint)
        with open(path, 'w', encoding='utf-8') as fh:
            fh.write(to_param_file(sc, with_comments=False))
        return path

    def hold_cpu_latency(self):
        """The run's CPU wake-up latency request (ros/scheduling.py), held by the
        launcher until stop() and by each node process it starts; refused: a warning,
        and the run goes on without it."""
        if self.cpu_latency_us is None:
            self.marks['cpu_latency_us'] = 'none'
            return
        try:
            self.cpu_latency.hold(self.cpu_latency_us)
        except OSError as exc:
            self.marks['cpu_latency_us'] = f'refused ({exc.strerror})'
            print(f'lamost_mount: warning: CPU wake-up latency {self.cpu_latency_us} us '
                  f'refused ({exc.strerror}): running on without it', file=sys.stderr)
            return
        self.marks['cpu_latency_us'] = str(self.cpu_latency_us)
        self.scheduling.setdefault('*', {})[CPU_LATENCY_ENV] = str(self.cpu_latency_us)

    def start(self):
        """Processes up, the graph discovered (raises on a timeout or a death)."""
        self.hold_cpu_latency()
        env = self._environment()
        params = self._params_file()
        warm_in_subprocess(env)          # no node compiles while the graph waits
        self.recording = Recording(self.sc, self.sink, self.reference_obj, self.targets)
        self.wall0 = time.monotonic()
        self.graph = Graph(params, env, self.log_dir, names=self.processes,
                           prefix=self.node_prefix, env_of=self.scheduling,
                           external=self.external)
        self._wait_for_graph()
        self._wait_for_writers()
        stream = self.sc.reference == 'trajectory' and not self.sc.operations  # (operated:
        if stream and not self.recording.wait_for_trajectory(   # a stream follows a slew)
                self.sc.axis_names, DISCOVERY_TIMEOUT_S, STOP):   # the client's first points
            print('lamost_mount: no trajectory came: the axes hold', file=sys.stderr)
        self.recording.node.open_gate()          # the plant may start
        self.marks['discovery_s'] = self.wall()

    def wall(self):
        return time.monotonic() - self.wall0

    @property
    def ours(self):
        """The package's nodes in this run (not the user's own)."""
        return [n for n in NODES if n not in self.external]

    def unwritten_topics(self):
        """Recorded topics no node of this run may publish: the other drive mode's
        command and input, and the reference when the controller is the user's."""
        return ((('reference',) if 'controller' in self.external else ())
                + unpublished(self.sc.drive_mode, self.sc.mode))

    def _wait_for_writers(self):
        """The recorder has matched every writer it records before the plant starts
        (the plant's start gate): a run loses no sample to a reader that matched late.
        At most DISCOVERY_TIMEOUT_S."""
        end = time.monotonic() + DISCOVERY_TIMEOUT_S
        while time.monotonic() < end and not STOP.is_set():
            if self.recording.node.writers_matched(skip=self.unwritten_topics()):
                return
            if self.graph.dead():
                raise GraphError(f'node exited during discovery: {self.graph.dead()}')
            time.sleep(POLL_S)

    def _wait_for_graph(self):
        end = time.monotonic() + DISCOVERY_TIMEOUT_S
        node = self.recording.node
        while time.monotonic() < end:
            if STOP.is_set():
                raise KeyboardInterrupt
            if set(self.ours) <= set(node.get_node_names()):
                return
            if self.graph.dead():
                raise GraphError(f'node exited during discovery: {self.graph.dead()}')
            time.sleep(POLL_S)
        raise GraphError(f'discovery timed out after {DISCOVERY_TIMEOUT_S:.0f} s; visible '
                         f'nodes: {sorted(node.get_node_names())}')

    # ------------------------------------------------------------------ supervision
    def poll(self):
        """One supervision step; False when the run is over (finished, failed,
        timed out; KeyboardInterrupt on a stop request)."""
        if STOP.is_set():
            raise KeyboardInterrupt
        rec = self.recording.node
        if self._complete(rec):
            return False
        if self.monitor is not None:
            self.monitor(self.graph, rec)
        sim_now = rec.truth_samples() / self.sc.rate_hz
        self._inject_faults(sim_now)
        self.restarts.note_returns(rec, self.wall)
        if not self._handle_deaths(rec, sim_now):
            return False
        if self.wall() > self.timeout_s:
            self.failure = (f'run timed out after {self.timeout_s:.0f} s (plant finished: '
                            f"{rec.plant_status().get('finished')}, truth samples recorded: "
                            f'{rec.truth_samples()} of {self.n_steps}, per topic: '
                            f'{dict(rec.received)})')
            return False
        self._show_progress(rec)
        return True

    def _complete(self, rec):
        """The plant finished and every sample arrived, or the recorder made no
        progress for 3 s after the plant finished (reported as samples_missing)."""
        if 'first_sample_s' not in self.marks and rec.truth_samples() > 0:
            self.marks['first_sample_s'] = self.wall()      # start-up: launch -> sample
            if 'finished' not in self.marks:    # else no CPU figure (it would be negative)
                self.cpu_from = self.graph.cpu_seconds()
        if 'finished' not in self.marks:
            if rec.plant_status().get('finished') != 'True':
                return False
            self.marks['finished'] = self._progress = time.monotonic()
            self._count = -1
            self.cpu_to = self.graph.cpu_seconds()
        count = rec.truth_samples()
        if count >= self.n_steps:
            return True
        if count != self._count:
            self._count, self._progress = count, time.monotonic()
        return time.monotonic() - self._progress > 3.0

    def _inject_faults(self, sim_now):
        for name in self.faults.due(sim_now):
            self.graph.kill(name)
            if self.progress:
                print(f'  fault: killed {name} at {sim_now:.2f} s simulated',
                      file=sys.stderr, flush=True)

    def _handle_deaths(self, rec, sim_now):
        """Restart dead nodes; False (and a failure) when that is not allowed."""
        dead = self.graph.dead()
        if not dead:
            return True
        bad = self.restarts.refused(dead)
        if bad:
            self.failure = f'node(s) exited during the run: {bad}'
            if 'plant' in bad and self.restarts.respawn:
                self.failure += ' (the plant died before its first checkpoint)'
            return False
        self.restarts.restart(self.graph, rec, dead, sim_now, self.wall)
        if self.progress:
            for name, code in dead.items():
                print(f'  {name} exited ({code}) at {sim_now:.2f} s simulated: restarted',
                      file=sys.stderr, flush=True)
        return True

    def _show_progress(self, rec):
        tty = sys.stderr.isatty()
        now = self.wall()
        if not self.progress or now - self.marks.get('printed', -1e9) < (1.0 if tty else 10.0):
            return
        self.marks['printed'] = now
        print(f'{chr(13) if tty else ""}  {self.sc.mode}: '
              f'{rec.truth_samples() / self.sc.rate_hz:6.1f} / {self.sc.duration_s:g} s '
              f'simulated, {now:6.1f} s wall', end='' if tty else '\n', file=sys.stderr,
              flush=True)

    def drain(self):
        """Let the last samples of the other topics arrive (a node off the loop's
        critical path may lag): until complete or no progress for 2 s; then the
        nodes' final counters (a status each sends after the plant finished)."""
        rec = self.recording.node
        self._drain_topics(rec)
        done = self.marks.get('finished')
        end = time.monotonic() + FINAL_STATUS_S
        names = [] if done is None else list(self.ours)
        while names and time.monotonic() < end and not STOP.is_set():
            names = [n for n in names if not rec.status_since(n, done)]
            time.sleep(POLL_S)

    def _drain_topics(self, rec):
        mark = (-1, time.monotonic())
        while self.failure is None and not STOP.is_set():
            truth = rec.truth_samples()
            lagging = [n for n in rec.received.values() if n < truth - 1]
            if not lagging:
                return
            n = sum(lagging)
            if n != mark[0]:
                mark = (n, time.monotonic())
            elif time.monotonic() - mark[1] > 2.0:
                return
            time.sleep(POLL_S)

    # ------------------------------------------------------------------ end
    def stop(self):
        """Stop the nodes (whatever happened); their CPU time and exit codes."""
        self.cpu = self.graph.cpu_seconds() if self.graph is not None else {}
        self.exit_codes = self.graph.stop() if self.graph is not None else {}
        self.cpu_latency.release()
        self.marks['wall_time_s'] = self.wall() if self.graph is not None else 0.0
        if self.progress:
            print(file=sys.stderr)

    def record(self):
        """The RunRecord of the stopped run (the last returns of restarted nodes the
        recorder saw included)."""
        rec = self.recording.node
        self.restarts.note_returns(rec, self.wall)
        self.record_files = self.recording.finish() or self.record_files
        return RunRecord(
            scenario=self.sc, layout=self.layout, processes=self.processes,
            domain=self.domain, recorder=rec, reference_obj=self.reference_obj,
            marks=frozen(self.marks), cpu_at_first_sample=frozen(self.cpu_from),
            cpu_at_finish=frozen(self.cpu_to), cpu_at_stop=frozen(self.cpu),
            exit_codes=frozen(self.exit_codes), restarts=frozen(self.restarts.counts),
            interruptions=tuple(self.restarts.events), failure=self.failure,
            interrupted=self.interrupted, record_path=self.record_path,
            record_files=self.record_files, plot_dir=self.plot, log_dir=self.log_dir)

    def close(self):
        """Close the recorder; remove the logs of a run that went well (a temporary
        folder of its own)."""
        if self.recording is not None:
            self.recording.close()
        if self.failure is None and self.own_logs and not self.interrupted:
            for name in os.listdir(self.log_dir):
                os.unlink(os.path.join(self.log_dir, name))
            os.rmdir(self.log_dir)

    def result(self):
        """The metrics dict of the stopped run (tools/launch/report.py); closes it."""
        try:
            return report(self.record())
        finally:
            self.close()


def run_graph(sc, **options):
    """Run the node graph on scenario ``sc`` (options: see GraphRun); the metrics
    (with 'failure' when the graph did not come up or a node could not be restarted,
    'interrupted' after a stop request)."""
    run = GraphRun(sc, **options)
    try:
        run.start()
        while run.poll():
            time.sleep(POLL_S)
        run.drain()
    except KeyboardInterrupt:
        run.interrupted = True
    except GraphError as exc:                # the graph did not come up
        run.failure = str(exc)
    except BaseException:                    # a crash: stop the nodes, then go
        run.stop()
        if run.recording is not None:
            run.recording.close()
        raise
    run.stop()
    return run.result()

"""lamost-mount-launch: run the plant, observer and controller nodes as a graph.

Starts the three nodes as separate processes with one parameter file, on an
isolated ROS_DOMAIN_ID (unless --domain-id or ROS_DOMAIN_ID is given) with
localhost-only discovery (unless ROS_AUTOMATIC_DISCOVERY_RANGE is set), waits
for discovery by polling the graph, runs for the scenario's duration (or until
Ctrl-C), shows progress, stops every node (SIGINT, then SIGTERM, then SIGKILL;
children also get SIGTERM if the launcher itself dies) and prints the metrics.

Node failures: a dead node is restarted (at most MAX_RESTARTS times per
node; ``--no-respawn`` ends the run instead) and the run goes on - the plant
resumes from its checkpoint (plant_node.py, saved in the run's log
directory), the observer and the controller start fresh; the metrics list every interruption (``interruptions``: node,
exit code, simulated and wall time of the death, of the restart and of the
node's first output after it) and the time the tracking error took to come
back within its range before the fault (``recovery_s``: until the first 1 s
in which every 0.2 s window's RMS is below 1.5 x the worst window before;
metrics.recovery_time).
``--fault NODE@T`` kills NODE (SIGKILL) when the simulation reaches T s, to
study exactly that. A plant that dies before its first checkpoint ends the
run (reported).

Usage: ``lamost-mount-launch --mode lockstep --reference sine --duration 20``
(also ``python -m lamost_mount.launch``).
"""
import ctypes
import json
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

from .nodes.common import PARENT_ENV
from .scenario import ConfigError, to_param_file
from .sim import build_parser, scenario_from_args

NODES = ('plant', 'observer', 'controller')
DISCOVERY_TIMEOUT_S = 30.0
RESPAWNABLE = ('plant', 'observer', 'controller')
RECOVERY_HOLD_S = 1.0      # recovery_s: back within range for this long
MAX_RESTARTS = 5
#: the topic each node publishes per sample (its first output after a restart)
OUTPUT_OF = {'plant': 'truth', 'observer': 'observer_state', 'controller': 'reference'}


#: set by SIGINT / SIGTERM (stop_on_signals): the run in progress ends cleanly
STOP = threading.Event()


def stop_on_signals():
    """SIGINT and SIGTERM end the run in progress: its nodes are stopped and what
    was measured is reported (run_graph polls STOP; the handler only sets it)."""
    def handler(_signum, _frame):
        STOP.set()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)


def _pdeathsig():
    """In the child: get SIGTERM when the launcher dies (Linux prctl)."""
    try:
        libc = ctypes.CDLL('libc.so.6', use_errno=True)
        libc.prctl(1, signal.SIGTERM)          # PR_SET_PDEATHSIG
    except OSError:
        pass


def node_command(name, params_file, extra=()):
    """argv starting node ``name`` with the current interpreter."""
    module = name if name == 'container' else f'{name}_node'
    return [sys.executable, '-m', f'lamost_mount.nodes.{module}', '--ros-args',
            '--params-file', params_file, *extra]


class Graph:
    """The three node processes of a run and their shutdown."""

    def __init__(self, params_file, env, log_dir, names=NODES, extra=(), prefix=None):
        self.procs = {}
        self.logs = {}
        self._spec = (params_file, env, tuple(extra))
        #: {node: argv prefix}, e.g. ['ip', 'netns', 'exec', 'A'] (multi-host test)
        self.prefix = dict(prefix or {})
        for name in names:
            self.logs[name] = open(os.path.join(log_dir, f'{name}.log'), 'wb')
            self._start(name)

    def _start(self, name):
        params_file, env, extra = self._spec
        # the node stops when its parent (this process) is gone (nodes.common.StopRequest)
        env = dict(env, **{PARENT_ENV: str(os.getpid())})
        self.procs[name] = subprocess.Popen(
            [*self.prefix.get(name, ()), *node_command(name, params_file, extra)], env=env,
            stdout=self.logs[name],
            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True, preexec_fn=_pdeathsig)

    def kill(self, name, sig=signal.SIGKILL):
        try:
            os.killpg(self.procs[name].pid, sig)
        except ProcessLookupError:
            pass
        self.procs[name].wait(timeout=10.0)

    def respawn(self, name):
        """Start a dead node again (same command, same parameter file)."""
        self.logs[name].write(b'\n--- restarted by lamost-mount-launch ---\n')
        self.logs[name].flush()
        self._start(name)

    def cpu_seconds(self):
        """{name: user + system CPU seconds so far} of the running nodes."""
        out = {}
        tick = os.sysconf('SC_CLK_TCK')
        for n, p in self.procs.items():
            try:
                with open(f'/proc/{p.pid}/stat', 'rb') as fh:
                    fields = fh.read().rsplit(b')', 1)[1].split()
                out[n] = (int(fields[11]) + int(fields[12])) / tick
            except (OSError, IndexError, ValueError):
                pass
        return out

    def dead(self):
        """{name: returncode} of nodes that exited."""
        return {n: p.returncode for n, p in self.procs.items() if p.poll() is not None}

    def stop(self, timeout=5.0):
        """Stop every node; escalate SIGINT -> SIGTERM -> SIGKILL; reap all."""
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 2.0),
                          (signal.SIGKILL, 2.0)):
            alive = [p for p in self.procs.values() if p.poll() is None]
            if not alive:
                break
            for p in alive:
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + wait
            for p in alive:
                try:
                    p.wait(timeout=max(0.0, end - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        for log in self.logs.values():
            log.close()
        return {n: p.returncode for n, p in self.procs.items()}


def pick_domain_id(args_domain):
    if args_domain is not None:
        return int(args_domain)
    env = os.environ.get('ROS_DOMAIN_ID')
    if env not in (None, ''):
        return int(env)
    return random.SystemRandom().randint(1, 101)


def wait_for_graph(node, procs, timeout=DISCOVERY_TIMEOUT_S):
    """Poll the ROS graph until the three nodes are visible; raise on timeout/death
    (KeyboardInterrupt on a stop request)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if STOP.is_set():
            raise KeyboardInterrupt
        names = set(node.get_node_names())
        if all(n in names for n in NODES):
            return
        if procs.dead():
            raise RuntimeError(f'node exited during discovery: {procs.dead()}')
        time.sleep(0.05)
    raise RuntimeError(f'discovery timed out after {timeout:.0f} s; visible nodes: '
                       f'{sorted(node.get_node_names())}')


def run_graph(sc, domain_id=None, progress=True, timeout_s=None, log_dir=None,
              container=False, record=None, plot=None, faults=(), respawn=True,
              monitor=None, node_prefix=None):
    """Run the node graph on scenario ``sc``; return the metrics dict.

    ``faults``: (node, simulated time [s]) pairs: SIGKILL the node then.
    ``respawn``: restart a dead observer / controller and go on.
    ``monitor(graph, recorder)``: called every 50 ms while the run goes on.
    ``node_prefix``: {node: argv prefix} to start a node elsewhere (another
    network namespace in the multi-host test)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from .nodes.recorder_node import RecorderNode

    for n, t in faults:
        if n not in NODES or container:
            raise ValueError(f'fault: unknown node {n!r} (one of {", ".join(NODES)}; '
                             'not with the container)')
    domain = pick_domain_id(domain_id)
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '1')
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = env['ROS_AUTOMATIC_DISCOVERY_RANGE']
    own_logs = log_dir is None
    log_dir = log_dir or tempfile.mkdtemp(prefix='lamost_mount_')
    params_file = os.path.join(log_dir, 'params.yaml')
    checkpoint = os.path.join(log_dir, 'plant.ckpt')
    for stale in (checkpoint, checkpoint + '.tmp'):      # a previous run's: never resume it
        if os.path.exists(stale):
            os.unlink(stale)
    with open(params_file, 'w', encoding='utf-8') as fh:
        run_sc = sc.replace(checkpoint_file=checkpoint) if respawn and not container else sc
        fh.write(to_param_file(run_sc, with_comments=False))
    n_steps = int(round(sc.duration_s * sc.rate_hz))
    if timeout_s is None:
        timeout_s = 60.0 + (sc.duration_s * 20.0 if sc.mode == 'lockstep'
                            else sc.duration_s * 1.5)

    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    # the launcher handles SIGINT/SIGTERM itself (stop the nodes, then report)
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    recorder = RecorderNode(sc.rate_hz, record=record is not None, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(recorder)
    def _spin():
        try:
            executor.spin()
        except Exception:  # noqa: BLE001 - ends with the context at shutdown
            if context.ok():
                raise
    spin = threading.Thread(target=_spin, daemon=True)
    spin.start()
    graph = Graph(params_file, env, log_dir,
                  names=('container',) if container else NODES, prefix=node_prefix)
    wall0 = time.monotonic()
    interrupted = False
    failure = None
    pending_faults = sorted(((float(t), n) for n, t in faults), reverse=True)
    events = []                 # interruptions, filled while running
    restarts = {n: 0 for n in NODES}
    try:
        wait_for_graph(recorder, graph)
        t_discovered = time.monotonic() - wall0
        last_print = 0.0
        finished_at = None
        last_count = -1
        while True:
            time.sleep(0.05)
            if STOP.is_set():
                raise KeyboardInterrupt
            status = recorder.plant_status()
            if finished_at is None and status.get('finished') == 'True':
                finished_at = time.monotonic()
            # done: the plant finished and every sample arrived, or the recorder
            # made no progress for 3 s (samples lost: reported as samples_missing)
            if finished_at is not None:
                count = recorder.truth_samples()
                if count >= n_steps:
                    break
                if count != last_count:
                    last_count, finished_at = count, time.monotonic()
                elif time.monotonic() - finished_at > 3.0:
                    break
            if monitor is not None:
                monitor(graph, recorder)
            sim_now = recorder.truth_samples() / sc.rate_hz
            while pending_faults and sim_now >= pending_faults[-1][0]:
                _, name = pending_faults.pop()
                graph.kill(name)
                if progress:
                    print(f'  fault: killed {name} at {sim_now:.2f} s simulated',
                          file=sys.stderr, flush=True)
            for ev in events:             # first output of a restarted node
                if ev.get('back_wall_s') is None and ev['node'] in OUTPUT_OF and \
                        len(recorder.raw[OUTPUT_OF[ev['node']]]) > ev['_count']:
                    ev['back_wall_s'] = time.monotonic() - wall0
            _note_first_samples(events, recorder)
            dead = graph.dead()
            if dead and finished_at is None:
                bad = {n: c for n, c in dead.items()
                       if not (respawn and n in RESPAWNABLE and restarts[n] < MAX_RESTARTS
                               and (n != 'plant' or os.path.exists(checkpoint)))}
                if bad:
                    failure = f'node(s) exited during the run: {bad}'
                    if 'plant' in bad and respawn:
                        failure += ' (the plant died before its first checkpoint)'
                    break
                for name, code in dead.items():
                    restarts[name] += 1
                    events.append({'node': name, 'exit_code': code,
                                   'died_sim_s': sim_now,
                                   'died_wall_s': time.monotonic() - wall0,
                                   '_count': len(recorder.raw[OUTPUT_OF[name]]),
                                   '_dead_pid': recorder.status(name).get('pid'),
                                   'back_wall_s': None})
                    graph.respawn(name)
                    events[-1]['restarted_wall_s'] = time.monotonic() - wall0
                    if progress:
                        print(f'  {name} exited ({code}) at {sim_now:.2f} s simulated: '
                              'restarted', file=sys.stderr, flush=True)
            now = time.monotonic()
            if now - wall0 > timeout_s:
                failure = f'run timed out after {timeout_s:.0f} s'
                break
            tty = sys.stderr.isatty()
            if progress and now - last_print >= (1.0 if tty else 10.0):
                last_print = now
                k = recorder.truth_samples()
                print(f'{chr(13) if tty else ""}  {sc.mode}: {k / sc.rate_hz:6.1f} / '
                      f'{sc.duration_s:g} s simulated, {now - wall0:6.1f} s wall',
                      end='' if tty else '\n', file=sys.stderr, flush=True)
        # let the last samples of the other topics arrive (a node off the loop's
        # critical path, e.g. the observer beside hosm_levant, may lag): until complete
        # or no progress for 2 s
        mark = (-1, time.monotonic())
        while failure is None and not STOP.is_set():
            lagging = [v for v in recorder.raw.values()
                       if len(v) < recorder.truth_samples() - 1]
            if not lagging:
                break
            n = sum(len(v) for v in lagging)
            if n != mark[0]:
                mark = (n, time.monotonic())
            elif time.monotonic() - mark[1] > 2.0:
                break
            time.sleep(0.05)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        cpu = graph.cpu_seconds()
        codes = graph.stop()
        if progress:
            print(file=sys.stderr)
    wall = time.monotonic() - wall0
    status = recorder.plant_status()
    recorder_status = {n: recorder.status(n) for n in NODES}
    try:
        from .reference import make_reference
        m, _, col = recorder.score(sc.settle_s, n_steps, reference_obj=make_reference(sc))
        _note_first_samples(events, recorder)
        m['interruptions'] = _interruptions(events, recorder, col, sc)
        if plot is not None:
            from .nodes.recorder_node import plot_traces
            from .plot import friction_figure, trace_figures
            os.makedirs(plot, exist_ok=True)
            friction_figure(sc, os.path.join(plot, 'fig2_friction.png'))
            m['figures'] = trace_figures(plot_traces(col), sc.reference, sc.settle_s, plot)
    except (RuntimeError, ValueError) as exc:
        m = {'error': str(exc)}
    if record is not None:
        from .mcap_record import write_mcap
        write_mcap(record, sorted(recorder.bag, key=lambda r: r[3]))
        m['record'] = record
        m['recorded_messages'] = len(recorder.bag)
    rclpy.try_shutdown(context=context)      # wakes the spinning thread
    spin.join(timeout=5.0)
    executor.shutdown()
    recorder.destroy_node()

    def num(key, default=0.0):
        try:
            return float(status.get(key, default))
        except ValueError:
            return default

    m.update({
        'mode': sc.mode, 'reference': sc.reference, 'rate_hz': sc.rate_hz,
        'seed': sc.seed, 'duration_s': sc.duration_s,
        'sim_time_s': num('sim_time_s'), 'wall_time_s': wall,
        'run_wall_time_s': num('wall_time_s'),
        'discovery_s': locals().get('t_discovered', float('nan')),
        'late_commands': int(num('late_commands')),
        'missed_commands': int(num('missed_commands')),
        'late_ticks': int(num('late_ticks')),
        'rejected_commands': int(num('rejected_nonfinite') + num('rejected_future')),
        'resent_samples': int(num('resent')),
        'achieved_rate_hz': num('achieved_rate_hz'),
        'domain_id': domain, 'exit_codes': codes, 'interrupted': interrupted,
        'delay_compensation': sc.delay_compensation,
        'processes': 'container' if container else 'separate',
        'loop_latency_median_us': num('loop_latency_median_us', float('nan')),
        'loop_latency_p99_us': num('loop_latency_p99_us', float('nan')),
        'loop_latency_max_us': num('loop_latency_max_us', float('nan')),
        'cpu_percent': {n: 100.0 * c / wall for n, c in cpu.items()},
    })
    # per-hop topic latency (DDS source -> received timestamps, measured by the receiver)
    hops = {}
    for node, key in (('observer', 'hop_encoder'), ('controller', 'hop_state'),
                      ('plant', 'hop_command')):
        st = recorder_status.get(node, {})
        hops[key[4:]] = {q: float(st[f'{key}_{q}_us']) for q in ('median', 'p99', 'max')
                         if f'{key}_{q}_us' in st}
    m['hop_latency_us'] = hops
    m['restarts'] = {n: c for n, c in restarts.items() if c}
    m['injected_command_losses'] = int(num('injected_command_losses'))
    for key in ('safe_state_entries', 'safe_state_exits', 'answered_commands'):
        m[key] = int(num(key))
    m['commands_received'] = int(num('commands'))
    m['max_lateness_us'] = num('max_lateness_us', float('nan'))
    (m['applied_voltage_samples'], m['applied_voltage_max_abs'],
     m['zero_voltage_runs']) = _applied_voltage_counts(recorder, int(num('first_command_tick')))
    ctl = recorder_status.get('controller', {})
    for key, name in (('degraded_entries',) * 2, ('degraded_exits',) * 2,
                      ('degraded_commands',) * 2, ('last_degraded_sample',) * 2,
                      ('recovered_at_sample',) * 2, ('degraded_from_sample',) * 2,
                      ('commands', 'controller_commands')):
        try:
            m[name] = int(ctl.get(key, 0))
        except ValueError:
            m[name] = 0
    obs = recorder_status.get('observer', {})
    m['injected_encoder_losses'] = int(float(obs.get('injected_encoder_losses', 0)))
    m['observer_resyncs'] = int(float(obs.get('resyncs', 0)))
    # samples the observer never got (it stepped over them: lockstep then differs
    # from the offline loop) and voltages it had to replace
    m['observer_gaps'] = int(float(obs.get('gaps', 0)))
    m['observer_voltage_mismatch'] = int(float(obs.get('voltage_mismatch', 0)))
    if failure:
        m['failure'] = failure
        m['logs'] = log_dir
    elif own_logs and not interrupted:
        for name in os.listdir(log_dir):
            os.unlink(os.path.join(log_dir, name))
        os.rmdir(log_dir)
    return m


def _applied_voltage_counts(recorder, first_command_tick):
    """(recorded applied-voltage samples, largest |V|, runs of 0 V from the plant's first
    command on): the safe-state entries as the recorder saw them (metrics.zero_runs)."""
    from .metrics import zero_runs
    applied = recorder.series(('applied_voltage',))['applied_voltage']
    idx = sorted(applied)
    volts = [applied[i][0] for i in idx]
    first = next((n for n, i in enumerate(idx) if i >= first_command_tick), len(idx))
    return len(applied), max(map(abs, volts), default=0.0), zero_runs(volts, first)


def _note_first_samples(events, recorder):
    """The first sample a restarted node published, from its own diagnostics (a
    process id other than the dead one's): the recorder, itself a late joiner
    to the new process's topics, can miss its first samples (Fast DDS drops
    samples to late-joining reliable readers, eProsima/Fast-DDS#3822)."""
    for ev in events:
        if '_first_sample' in ev or '_dead_pid' not in ev:
            continue
        st = recorder.status(ev['node'])
        first = int(st.get('first_sample', -1) or -1)
        if st.get('pid') not in (None, ev['_dead_pid']) and first >= 0:
            ev['_first_sample'] = first


def _interruptions(events, recorder, col, sc):
    """The restarts of a run with their outage and the tracking recovery."""
    from .metrics import recovery_time, rms, window_rms
    from .units import rad_to_arcsec
    out = []
    series = recorder.series() if events else {}
    t = col['t']
    err = rad_to_arcsec(col['truth'][:, 0] - col['reference'][:, 0])
    ends = [e['died_sim_s'] for e in events[1:]] + [float('inf')]
    calm_from = sc.settle_s           # the pre-fault baseline starts after the last recovery
    for ev, until in zip(events, ends):
        first = ev.get('_first_sample')
        ev = {k: v for k, v in ev.items() if not k.startswith('_')}
        ev['first_sample'] = first             # the restarted node's own first output
        name = ev['node']
        # first output of the node after its death (sample indices, not float times)
        # the old process's stream runs on a little past the launcher's view of the
        # death (the recorder lags): the first gap after it is the outage; lockstep
        # (time stopped while the node was down) has none
        stream = sorted(series.get(OUTPUT_OF[name], {}))
        died_k = int(round(ev['died_sim_s'] * sc.rate_hz))
        near = [i for i in stream if i >= died_k - int(0.5 * sc.rate_hz)]
        last, back = None, None
        for a, b in zip(near, near[1:]):
            if b - a > 1 and b > died_k - 1:
                last, back = a, b
                break
        if back is None:
            before = [i for i in near if i <= died_k]
            last = before[-1] if before else died_k
            after = [i for i in near if i > last]
            back = after[0] if after else None
        if first is not None and first > last and (back is None or first < back):
            back = first                 # the node's own word: the recorder missed some
        ev['back_sim_s'] = back * sc.ts if back is not None else None
        ev['missing_samples'] = (back - last - 1) if back is not None else None
        pre = (t >= calm_from) & (t < ev['died_sim_s'])
        nominal = rms(err[pre]) if pre.any() else float('nan')
        ev['error_rms_before_arcsec'] = nominal
        before_w = window_rms(t, err, calm_from, ev['died_sim_s'])
        ev['recovery_threshold_arcsec'] = threshold = (1.5 * max(before_w) if before_w
                                                       else float('nan'))
        if ev['back_sim_s'] is not None and math.isfinite(threshold):
            during = (t >= ev['died_sim_s']) & (t < ev['back_sim_s'] + 0.5)
            ev['error_max_during_arcsec'] = (float(np.max(np.abs(err[during])))
                                             if during.any() else 0.0)
            upto = t < until                     # up to the next fault
            ev['recovery_s'] = recovery_time(t[upto], err[upto], ev['back_sim_s'], threshold,
                                             hold_s=RECOVERY_HOLD_S)
            # error profile after the node came back: RMS of each 0.5 s window
            prof = []
            for i in range(10):
                w = upto & (t >= ev['back_sim_s'] + 0.5 * i) & (t < ev['back_sim_s'] + 0.5 * (i + 1))
                if w.any():
                    prof.append(rms(err[w]))
            ev['error_rms_after_arcsec'] = prof
        else:
            ev['recovery_s'] = None
        if ev['back_sim_s'] is not None and ev['recovery_s'] is not None:
            calm_from = ev['back_sim_s'] + ev['recovery_s']
        else:
            calm_from = float('inf')          # not recovered: no baseline for a later fault
        out.append(ev)
    return out


def format_graph_summary(m):
    if 'position_error_rms_arcsec' not in m:
        return f"{m['mode']}: no result ({m.get('error', m.get('failure'))})"
    return (f"{m['mode']} graph, {m['reference']}, {m['rate_hz']:.0f} Hz, seed {m['seed']}: "
            f"position error RMS {m['position_error_rms_arcsec']:.5f}\" max "
            f"{m['position_error_max_arcsec']:.5f}\" (t >= {m['settle_s']:g} s); "
            f"disturbance nrmse {m['disturbance_estimate_nrmse']:.3f}, acceleration nrmse "
            f"{m['acceleration_estimate_nrmse']:.3f}, voltage RMS {m['voltage_rms']:.2f} V; "
            f"{m['sim_time_s']:.1f} s simulated in {m['run_wall_time_s']:.1f} s "
            f"({m['achieved_rate_hz']:.0f} samples/s), late {m['late_commands']}, "
            f"missed {m['missed_commands']}" + ''.join(
                f"; {ev['node']} died at {ev['died_sim_s']:.2f} s, back at "
                f"{_fmt(ev.get('back_sim_s'))} s, tracking recovered in "
                f"{_fmt(ev.get('recovery_s'))} s" for ev in m.get('interruptions', [])))


def _fmt(x):
    return 'never' if x is None else f'{x:.2f}'


def main(argv=None):
    ap = build_parser('lamost-mount-launch')
    ap.description = __doc__.split('\n')[0]
    ap.add_argument('--mode', choices=('lockstep', 'realtime'))
    ap.add_argument('--delay-compensation', action='store_true',
                    help='observer one-step prediction (realtime; lockstep with '
                         'command_delay_steps = 1)')
    ap.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID (default: isolated)')
    ap.add_argument('--record', metavar='FILE.mcap',
                    help='record every topic to MCAP (ROS 2 encoding); with --reference '
                         "both, '-sine'/'-slope' is inserted before the suffix")
    ap.add_argument('--fault', action='append', default=[], metavar='NODE@T',
                    help='kill NODE (plant, observer, controller) with SIGKILL when the '
                         'simulation reaches T s; repeatable')
    ap.add_argument('--no-respawn', action='store_true',
                    help='end the run when a node dies (default: restart observer or '
                         'controller and report the interruption)')
    ap.add_argument('--container', action='store_true',
                    help='the three nodes in one process (composition), one executor')
    args = ap.parse_args(argv)
    extra = []
    if args.mode:
        extra.append(f'mode={args.mode}')
    if args.delay_compensation:
        extra.append('delay_compensation=true')
    args.set = extra + args.set
    try:
        sc = scenario_from_args(args)
        faults = []
        for item in args.fault:
            name, sep, when = item.partition('@')
            if not sep or name not in NODES:
                raise ConfigError(f'--fault expects NODE@T with NODE one of '
                                  f'{", ".join(NODES)}, got {item!r}')
            try:
                faults.append((name, float(when)))
            except ValueError:
                raise ConfigError(f'--fault: T must be a number of seconds, got {when!r}')
    except ConfigError as exc:
        print(f'lamost-mount-launch: {exc}', file=sys.stderr)
        return 2
    stop_on_signals()
    refs = ['sine', 'slope'] if args.reference == 'both' else [sc.reference]
    results = []
    for ref in refs:
        record = args.record
        if record and len(refs) > 1:
            stem, ext = os.path.splitext(record)
            record = f'{stem}-{ref}{ext or ".mcap"}'
        m = run_graph(sc.replace(reference=ref), domain_id=args.domain_id,
                      progress=not args.quiet, container=args.container, record=record,
                      plot=args.plot, faults=faults, respawn=not args.no_respawn)
        print(format_graph_summary(m), flush=True)
        results.append(m)
        if 'failure' in m or m.get('interrupted') or STOP.is_set():
            break
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as fh:
            json.dump(results[0] if len(results) == 1 else results, fh, indent=2,
                      sort_keys=True, default=str)
            fh.write('\n')
    for m in results:
        if 'failure' in m:
            print(f"lamost-mount-launch: {m['failure']} (logs in {m.get('logs')})",
                  file=sys.stderr)
            return 1
        if m.get('interrupted'):
            return 130
    return 0


if __name__ == '__main__':
    sys.exit(main())

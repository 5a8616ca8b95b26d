"""lamost-mount-launch: the node graph on a scenario, with its metrics.

    lamost-mount-launch --mode lockstep --reference both --duration 20

Starts plant, observer and controller (tools/launch/graph.py: the run; layout.py,
supervision.py, faults.py, recording.py, report.py: its parts), prints the metrics
of each reference and writes them as JSON with --json. The launcher's name
notwithstanding this is a Python program, not a ROS 2 launch file (ros2launch is
not installable from PyPI).
"""
import argparse
import os
import shlex
import sys

from .operations_report import format_operations
from ...core.config import ConfigError
from ..cli import references, scenario_from_args, scenario_parser, star_run, write_json
from ...ros.scheduling import CPUS_ENV, parse_cpu_latency, parse_sched
from .graph import STOP, pick_domain_id, run_graph, stop_on_signals
from .layout import DEFAULT_CPU_LATENCY_US, LAYOUTS, NODES, check_name


def format_graph_summary(m):
    if 'position_error_rms_arcsec' not in m:
        return f"{m['mode']}: no result ({m.get('error', m.get('failure'))})"
    return (f"{m['mode']} graph, {m['reference']}, {m['rate_hz']:.0f} Hz, seed {m['seed']}: "
            f"{m['axis']} position error RMS {m['position_error_rms_arcsec']:.5f}\" max "
            f"{m['position_error_max_arcsec']:.5f}\" (t >= {m['settle_s']:g} s); "
            f"disturbance nrmse {m['disturbance_estimate_nrmse']:.3f}, acceleration nrmse "
            f"{m['acceleration_estimate_nrmse']:.3f}, voltage RMS {m['voltage_rms']:.2f} V; "
            f"{m['sim_time_s']:.1f} s simulated in {m['run_wall_time_s']:.1f} s "
            f"({_rates(m)}), late {m['late_commands']}, "
            f"missed {m['missed_commands']}" + ''.join(
                f"; {ev['node']} died at {ev['died_sim_s']:.2f} s, back at "
                f"{_fmt(ev.get('back_sim_s'))} s, tracking recovered in "
                f"{_fmt(ev.get('recovery_s'))} s" for ev in m.get('interruptions', []))
            + ''.join(_axis_summary(a) for a in list(m.get('axes', {}).values())[1:]))


def _rates(m):
    """Samples per wall second of the run, and in realtime the encoder's rate (its
    ticks, the start-up's and the end's waits left out)."""
    rate = m.get('encoder_rate_hz', 0.0)
    return f"{m['achieved_rate_hz']:.0f} samples/s" + (
        f', encoder {rate:.1f} Hz' if rate > 0 else '')


def _axis_summary(a):
    return (f"\n  {a['axis']} position error RMS {a['position_error_rms_arcsec']:.5f}\" max "
            f"{a['position_error_max_arcsec']:.5f}\"; disturbance nrmse "
            f"{a['disturbance_estimate_nrmse']:.3f}, acceleration nrmse "
            f"{a['acceleration_estimate_nrmse']:.3f}, voltage RMS {a['voltage_rms']:.2f} V")


def _fmt(x):
    return 'never' if x is None else f'{x:.2f}'


def build_parser():
    ap = scenario_parser('lamost-mount-launch', __doc__.split('\n')[0])
    ap.add_argument('--mode', choices=('lockstep', 'realtime'))
    ap.add_argument('--delay-compensation', nargs='?', type=int, const=1, metavar='D',
                    help='the observer predicts D samples ahead (default 1) and the '
                         'controller aims at k(t+D): set D to the loop delay in samples '
                         '(lockstep: with command_delay_steps = D)')
    ap.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID (default: isolated)')
    ap.add_argument('--record', metavar='FILE.mcap|DIR',
                    help='record every topic to MCAP (ROS 2 encoding) as the run goes: '
                         'one file, or with a size or duration limit (or a path not '
                         "ending in .mcap) rosbag2's directory of parts and "
                         "metadata.yaml; with --reference both, '-sine'/'-slope' is "
                         'inserted before the suffix')
    ap.add_argument('--record-max-bag-size', type=int, default=0, metavar='BYTES',
                    help='start a new part of the recording at this size (0: no limit)')
    ap.add_argument('--record-max-bag-duration', type=float, default=0.0, metavar='S',
                    help='start a new part when one spans this many seconds (0: no limit)')
    ap.add_argument('--record-fsync', action='store_true',
                    help='fsync every flushed chunk (a power cut loses at most ~1 s)')
    ap.add_argument('--fault', action='append', default=[], metavar='NODE@T',
                    help='kill NODE (plant, observer, controller; the processes layout) '
                         'with SIGKILL when the simulation reaches T s; repeatable')
    ap.add_argument('--no-respawn', action='store_true',
                    help='end the run when a node dies (default: restart it and report '
                         'the interruption)')
    ap.add_argument('--layout', type=layout_name, metavar='|'.join(LAYOUTS),
                    help="processes: one per node (default in lockstep, or with --fault / "
                         "--external); paired: the plant beside observer + controller in one "
                         "process; container: all three in one (default in realtime: a host "
                         "that takes a CPU away freezes the whole loop, which the plant's "
                         "slip absorbs)")
    ap.add_argument('--container', action='store_true', help='the same as --layout container')
    ap.add_argument('--external', action='append', default=[], metavar='NODE=COMMAND',
                    help='run your own node instead of NODE (observer or controller): '
                         'COMMAND is split as a shell splits words and gets --ros-args '
                         '--params-file FILE; repeatable')
    ap.add_argument('--sched', default='auto', metavar='auto|none|fifo:PRIO',
                    help='SCHED_FIFO for the node processes (PRIO 1-99; warned and ignored '
                         "where refused); 'none' for none. Default auto: fifo:10 in "
                         'realtime where it is permitted, for every process but the '
                         'busy-polling container and those asked to busy-poll')
    ap.add_argument('--cpus', action='append', default=[], metavar='PROCESS=CPUS',
                    help="pin a process (plant, paired, observer, controller, container, or "
                         "'*') to CPUs, e.g. plant=0 paired=1; repeatable")
    ap.add_argument('--busy-poll', action='append', default=[], metavar='PROCESS',
                    help="let a process (as for --cpus) poll for its messages without "
                         "sleeping, at the cost of a whole CPU; 'none' for no process. "
                         "Default: the container in realtime on a machine with 2 or more "
                         "CPUs, else none; repeatable")
    ap.add_argument('--cpu-latency-us', default=str(DEFAULT_CPU_LATENCY_US), metavar='US',
                    help='while the run lasts, ask that no CPU take longer than US '
                         'microseconds to wake from idle (/dev/cpu_dma_latency, needs root; '
                         "warned and ignored where refused); 'none' for no request. "
                         f'Default: {DEFAULT_CPU_LATENCY_US} (idle CPUs poll)')
    ap.add_argument('--foxglove', nargs='?', type=int, const=8765, metavar='PORT',
                    help='serve every topic live to Foxglove Studio on ws://127.0.0.1:PORT '
                         '(default 8765; lamost-mount-foxglove beside the graph)')
    return ap


def layout_name(text):
    """--layout's value: one of LAYOUTS (a renamed one refused with its new name)."""
    try:
        return check_name('layout', text, LAYOUTS)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_scheduling(args):
    """{process or '*': {environment}} for the node processes (ros/scheduling.py)."""
    out = {}
    for item in args.cpus:
        name, sep, cpus = item.partition('=')
        if not sep or not cpus.replace(',', '').isdigit():
            raise ConfigError(f'--cpus expects PROCESS=CPUS (e.g. plant=0), got {item!r}')
        out.setdefault(name, {})[CPUS_ENV] = cpus
    return out


def parse_busy_poll(items):
    """The processes of --busy-poll (None: the default, (): none)."""
    if not items:
        return None
    if 'none' in items:
        if len(items) > 1:
            raise ConfigError(f"--busy-poll: 'none' with processes {items}")
        return ()
    return tuple(items)


def parse_external(items):
    """{node: argv} of --external NODE=COMMAND."""
    out = {}
    for item in items:
        name, sep, cmd = item.partition('=')
        if not sep or name not in ('observer', 'controller') or not cmd.strip():
            raise ConfigError(f'--external expects NODE=COMMAND with NODE observer or '
                              f'controller, got {item!r}')
        out[name] = shlex.split(cmd)
    return out


def parse_faults(items):
    faults = []
    for item in items:
        name, sep, when = item.partition('@')
        if not sep or name not in NODES:
            raise ConfigError(f'--fault expects NODE@T with NODE one of {", ".join(NODES)}, '
                              f'got {item!r}')
        try:
            faults.append((name, float(when)))
        except ValueError:
            raise ConfigError(f'--fault: T must be a number of seconds, got {when!r}') from None
    return faults


def record_options(args):
    """BagWriter's options from the command line (checked there)."""
    return dict(max_bag_size=args.record_max_bag_size,
                max_bag_duration_s=args.record_max_bag_duration, fsync=args.record_fsync)


def record_path(record, ref, refs):
    if record and len(refs) > 1:
        stem, ext = os.path.splitext(record)
        return f'{stem}-{ref}{ext or ".mcap"}'
    return record


def main(argv=None):
    args = build_parser().parse_args(argv)
    view = None
    if args.foxglove is not None:         # the live view, a child on the graph's domain
        from ..inspection import foxglove_view
        args.domain_id = pick_domain_id(args.domain_id)
        view = foxglove_view.spawn_view(args.foxglove, args.domain_id)
    try:
        return launch(args)
    finally:
        if view is not None:
            foxglove_view.stop_view(view)


def launch(args):
    extra = (['mode=' + args.mode] if args.mode else []) + (
        ['delay_compensation=true', f'delay_compensation_steps={args.delay_compensation}']
        if args.delay_compensation else [])
    args.set = extra + args.set
    try:
        sc = scenario_from_args(args)
        faults = parse_faults(args.fault)
        scheduling = parse_scheduling(args)
        external = parse_external(args.external)
        busy_poll = parse_busy_poll(args.busy_poll)
        cpu_latency = parse_cpu_latency(args.cpu_latency_us)
        sched = parse_sched(args.sched)
    except (ConfigError, ValueError) as exc:
        print(f'lamost-mount-launch: {exc}', file=sys.stderr)
        return 2
    stop_on_signals()
    refs = references(args, sc)
    results = []
    for ref in refs:
        try:                                  # a star track the mount cannot follow: refused
            run_sc, track = star_run(sc.replace(reference=ref), ref)
        except ConfigError as exc:
            print(f'lamost-mount-launch: {exc}', file=sys.stderr)
            return 2
        try:
            m = run_graph(run_sc, domain_id=args.domain_id,
                          progress=not args.quiet, layout=args.layout,
                          container=args.container,
                          record=record_path(args.record, ref, refs), plot=args.plot,
                          faults=faults, respawn=not args.no_respawn, scheduling=scheduling,
                          external=external, reference_obj=track, busy_poll=busy_poll,
                          cpu_latency_us=cpu_latency, sched=sched,
                          record_options=record_options(args))
        except ValueError as exc:            # a fault or a recording option refused
            print(f'lamost-mount-launch: {exc}', file=sys.stderr)
            return 2
        print(format_graph_summary(m), flush=True)
        for line in format_operations(m):
            print(line, flush=True)
        results.append(m)
        if 'failure' in m or m.get('interrupted') or STOP.is_set():
            break
    if args.json:
        write_json(args.json, results)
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

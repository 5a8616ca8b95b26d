"""Which processes a run starts and how they are scheduled.

The LAYOUTS group the same three nodes into processes: one per node
('processes'), the plant beside a process composing observer and controller
('paired'), or all in one ('container'). The defaults here - the layout, the
SCHED_FIFO request of ``--sched auto``, the busy-polling processes - follow what
holds 1 kHz on a two-core machine (docs/results.md); :func:`plan_scheduling`
turns the user's requests and these defaults into each process's environment
(ros/scheduling.py reads it) and refuses the combinations that starve a CPU.
"""
import functools
import os
import sys
import threading

from ...ros.scheduling import BUSY_POLL_ENV, SCHED_ENV

NODES = ('plant', 'observer', 'controller')
#: the processes of each layout: the same three nodes on the same topics
LAYOUTS = {'processes': NODES, 'paired': ('plant', 'paired'), 'container': ('container',)}
#: process -> the nodes it runs in a container
COMPOSED = {'paired': ('observer', 'controller'), 'container': ()}
#: names no longer in use -> the layout or process that has the meaning now
RENAMED = {'servo': 'paired'}
#: the CPU wake-up latency a run asks for by default [us] (--cpu-latency-us)
DEFAULT_CPU_LATENCY_US = 0
#: the node processes' scheduling a realtime run asks for by default (--sched auto)
DEFAULT_FIFO = 'fifo:10'


def check_name(what, name, known):
    """``name`` if it is one of ``known``; a ValueError naming the valid values (and
    the new name of a renamed one) otherwise."""
    if name in known:
        return name
    if name in RENAMED:
        raise ValueError(f'{what} {name!r} is called {RENAMED[name]!r} (the plant in one '
                         'process, observer and controller composed in a second)')
    raise ValueError(f'{what} must be one of {", ".join(known)}, got {name!r}')


@functools.cache
def fifo_permitted():
    """Whether a thread of this process may take SCHED_FIFO (root, or an RLIMIT_RTPRIO
    that allows it), tried once on a short-lived thread of its own so that nothing
    else changes; the node processes it starts inherit the same rights."""
    granted = []

    def probe():
        try:                        # pid 0: the calling thread only (Linux)
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            granted.append(True)
        except (AttributeError, OSError):
            pass
    t = threading.Thread(target=probe, name='fifo-probe')
    t.start()
    t.join()
    return bool(granted)


def usable_cpus():
    """The CPUs this process (and the nodes it starts) may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def default_layout(sc, faults=(), external=None):
    """Three processes in lockstep; in realtime the container, all three nodes in one
    process (with SCHED_FIFO where permitted, else busy-polling: default_sched,
    default_busy_poll) - a host that takes a CPU away freezes the whole loop, which the
    plant's slip absorbs, where a loop split over processes on two CPUs loses the
    commands of the frozen one (docs/robustness.md) - unless a fault or a user's node
    needs a node in a process of its own (then three processes)."""
    if sc.mode != 'realtime' or faults or external:
        return 'processes'
    return 'container'


def choose_layout(sc, layout=None, container=False, faults=(), external=None):
    """The run's layout: 'container' if asked so, the given one, or the default."""
    if container:
        return 'container'
    if layout is not None:
        return check_name('layout', layout, LAYOUTS)
    return default_layout(sc, faults, external)


def default_sched(sc, layout):
    """The SCHED_FIFO request of ``--sched auto``: DEFAULT_FIFO in realtime where it
    is permitted, every layout; None otherwise (lockstep waits on its messages, a
    deadline never passes)."""
    if sc.mode == 'realtime' and fifo_permitted():
        return DEFAULT_FIFO
    return None


def default_busy_poll(sc, layout, cpus=None):
    """The processes that busy-poll unless the user says otherwise: in realtime the
    container, when the machine has a second CPU for everything else and the container
    has no SCHED_FIFO (the launcher leaves a real-time process out: _add_busy_poll)."""
    cpus = usable_cpus() if cpus is None else cpus
    if sc.mode == 'realtime' and layout == 'container' and cpus >= 2:
        return ('container',)
    return ()


def layout_processes(layout, external):
    """The processes of a layout when the user replaced some nodes with their own."""
    procs = list(LAYOUTS[layout])
    for name in external:
        if layout == 'container' or name == 'plant':
            raise ValueError(f'external {name!r}: only the observer or the controller, not '
                             'with the container layout')
        if name not in procs:
            procs.append(name)                # out of the paired process, its own
    return tuple(procs)


def node_command(name, params_file, extra=(), external=None):
    """argv starting process ``name`` (a node, 'paired' or 'container') with the
    current interpreter; ``external``: {node: argv} of nodes the user replaced (they
    get the parameter file too)."""
    external = external or {}
    ros_args = ['--ros-args', '--params-file', params_file, *extra]
    if name in external:
        return [*external[name], *ros_args]
    if name in COMPOSED:
        nodes = [n for n in COMPOSED[name] if n not in external]
        return [sys.executable, '-m', 'lamost_mount.ros.container', *nodes, *ros_args]
    return [sys.executable, '-m', f'lamost_mount.ros.{name}_node', *ros_args]


def plan_scheduling(sc, layout, processes, scheduling=None, sched='auto', busy_poll=None):
    """({process or '*': {environment}}, the busy-polling processes) of a run: the
    given ``scheduling`` (CPU affinity, ...), the SCHED_FIFO request ``sched`` and
    ``busy_poll`` (None: the default) added to it."""
    for name in scheduling or {}:
        if name in RENAMED:
            check_name('process', name, processes)
    env = {k: dict(v) for k, v in (scheduling or {}).items()}
    _add_sched(env, sc, layout, processes, sched, busy_poll)
    return env, _add_busy_poll(env, sc, layout, processes, busy_poll)


def _add_sched(env, sc, layout, processes, sched, busy_poll):
    """SCHED_FIFO for the node processes: 'fifo:PRIO' for all of them, 'none' for
    none, 'auto' (unless ``env`` asks already) default_sched for every process not
    asked to busy-poll."""
    if sched == 'none':
        return
    if sched != 'auto':
        env.setdefault('*', {})[SCHED_ENV] = sched
        return
    fifo = default_sched(sc, layout)
    polling = set(busy_poll or ())
    if not fifo or '*' in polling or any(SCHED_ENV in v for v in env.values()):
        return
    for name in processes:
        if name not in polling:
            env.setdefault(name, {})[SCHED_ENV] = fifo


def _add_busy_poll(env, sc, layout, processes, busy_poll):
    """Ask the processes of ``busy_poll`` (None: the default) to busy-poll; never one
    with SCHED_FIFO (a real-time thread that never sleeps starves the others on
    its CPU): that is refused, and the default leaves those out. Each polling
    process takes a whole CPU: more of them than the run's CPUs are refused too."""
    fifo = {n for n in processes if SCHED_ENV in {**env.get('*', {}), **env.get(n, {})}}
    if busy_poll is None:
        busy_poll = [n for n in default_busy_poll(sc, layout) if n not in fifo]
    for name in busy_poll:
        if name != '*' and name not in processes:
            if name in RENAMED:
                check_name('busy poll: process', name, processes)
            raise ValueError(f'busy poll: unknown process {name!r} (in the {layout} '
                             f'layout one of {", ".join(processes)}, or *)')
        if fifo & (set(processes) if name == '*' else {name}):
            raise ValueError(f'busy poll: {name!r} also asks for SCHED_FIFO, which would '
                             'starve every other thread on its CPU')
        env.setdefault(name, {})[BUSY_POLL_ENV] = '1'
    polling = set(processes) if '*' in busy_poll else set(busy_poll)
    cpus = usable_cpus()
    if len(polling) > cpus:
        raise ValueError(f'busy poll: {len(polling)} processes ({", ".join(sorted(polling))})'
                         f' would each take a whole CPU of the {cpus} this run may use; '
                         f'at most {cpus}')
    return tuple(busy_poll)

"""Scheduling of a node process: a 1 ns timer slack always; CPU affinity,
SCHED_FIFO and busy polling on request.

Timer slack (``prctl(PR_SET_TIMERSLACK)``, Linux): the kernel may defer a timed
wake-up of a normal process by this much to merge it with others (50 us by
default); the plant's tick is such a wake-up. 1 ns asks for the wake-up on time.

Busy polling: the process's runtime never sleeps in its wait set, it polls it
without a timeout, so the thread is running when the next message or tick comes.
It costs a whole CPU. On the virtual machine of docs/results.md a thread that
sleeps between samples, even for 0.1 ms, comes back to cold caches and runs the
same sample's code two to three times slower than one that never sleeps.

The launcher asks for them in the environment (``--sched fifo:PRIO``,
``--cpus NODE=CPUS``, ``--busy-poll PROCESS``): LAMOST_MOUNT_SCHED (e.g.
'fifo:10'), LAMOST_MOUNT_CPUS (e.g. '1' or '0,1') and LAMOST_MOUNT_BUSY_POLL
('1'). :func:`apply` sets them for the process before rclpy starts its threads
(which then inherit them); what the kernel refused is warned about and the node
runs on. :data:`APPLIED` is what the node reports on /diagnostics.
"""
import ctypes
import os
import sys

SCHED_ENV = 'LAMOST_MOUNT_SCHED'
CPUS_ENV = 'LAMOST_MOUNT_CPUS'
BUSY_POLL_ENV = 'LAMOST_MOUNT_BUSY_POLL'
#: what this process runs with, for /diagnostics
APPLIED = {'sched': 'other', 'cpus': 'all', 'timer_slack_ns': 'default', 'busy_poll': 'off'}
PR_SET_TIMERSLACK = 29


def _warn(name, msg):
    print(f'[{name}] warning: {msg}; running on without it', file=sys.stderr, flush=True)


def apply(name, env=os.environ):
    """Set the scheduling the environment asks for; returns APPLIED."""
    _timer_slack(name)
    busy = env.get(BUSY_POLL_ENV, '')
    if busy not in ('', '0', '1'):
        _warn(name, f'{BUSY_POLL_ENV}={busy!r} not understood (0 or 1)')
    APPLIED['busy_poll'] = 'on' if busy == '1' else 'off'
    cpus = env.get(CPUS_ENV, '')
    if cpus:
        try:
            os.sched_setaffinity(0, {int(c) for c in cpus.split(',')})
            APPLIED['cpus'] = cpus
        except (OSError, ValueError) as exc:
            _warn(name, f'CPU affinity {cpus!r} refused ({exc})')
    sched = env.get(SCHED_ENV, '')
    if sched:
        policy, _, prio = sched.partition(':')
        try:
            if policy != 'fifo':
                raise ValueError(f'unknown policy {policy!r} (only fifo)')
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(prio or 10)))
            APPLIED['sched'] = f'fifo:{int(prio or 10)}'
        except (OSError, ValueError) as exc:
            _warn(name, f'scheduling {sched!r} refused ({exc})')
    return APPLIED


def _timer_slack(name, ns=1):
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_TIMERSLACK, ns, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), os.strerror(ctypes.get_errno()))
        APPLIED['timer_slack_ns'] = str(ns)
    except (OSError, AttributeError) as exc:
        _warn(name, f'timer slack {ns} ns refused ({exc})')

"""What every node reports on /diagnostics, and the latency and rate meters.

A node publishes one DiagnosticStatus ('lamost_mount/<node>') at 1 Hz: its
counters as key/value strings, with its process id (the launcher tells a
restarted process from the dead one). :func:`status_values` reads them back.
"""
from collections import deque
import os
import time

from . import scheduling
from .messages import JOINT

#: latency windows: the last this many samples (bounded memory in long runs)
WINDOW = 100_000


def diag_status(name, level, message, values):
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    st = DiagnosticStatus(name=name, hardware_id=JOINT, message=message)
    st.level = bytes([level]) if isinstance(level, int) else level
    st.values = [KeyValue(key=k, value=(f'{v:.6g}' if isinstance(v, float) else str(v)))
                 for k, v in values.items()]
    return st


def publish_status(pub, name, level, message, values, stamp):
    """Publish one DiagnosticArray holding this node's status, stamped ``stamp``."""
    from diagnostic_msgs.msg import DiagnosticArray
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    arr.status = [diag_status(name, level, message,
                              dict(values, pid=os.getpid(), **scheduling.APPLIED))]
    pub.publish(arr)


class StatusValues(dict):
    """A node's last status as published (strings), with typed getters."""

    def number(self, key, default=0.0):
        try:
            return float(self.get(key, default))
        except (TypeError, ValueError):
            return default

    def integer(self, key, default=0):
        return int(self.number(key, default))


def percentiles(values, prefix):
    """{prefix_median_us, prefix_p99_us, prefix_max_us} of a latency window [us]."""
    if not values:
        return {}
    lat = sorted(values)
    return {f'{prefix}_median_us': lat[len(lat) // 2],
            f'{prefix}_p99_us': lat[min(len(lat) - 1, int(0.99 * len(lat)))],
            f'{prefix}_max_us': lat[-1]}


class HopLatency:
    """Per-hop topic latency of one input: DDS received - source timestamp [us].

    Both stamps come from the middleware's MessageInfo (system clock, the same on
    one host): the publish-to-take latency of that topic."""

    def __init__(self):
        self.samples = deque(maxlen=WINDOW)

    def add(self, info):
        try:
            dt = (info['received_timestamp'] - info['source_timestamp']) / 1000.0
        except (KeyError, TypeError):
            return
        self.samples.append(dt)

    def summary(self, prefix):
        return percentiles(self.samples, prefix)


class RateMeter:
    """Events per wall second between two calls of :meth:`rate` (loop rate)."""

    def __init__(self):
        self._mark = None

    def rate(self, count):
        now = time.monotonic()
        last_n, last_t = self._mark if self._mark is not None else (count, now)
        self._mark = (count, now)
        return (count - last_n) / (now - last_t) if now > last_t else 0.0


class Trace:
    """Time stamps of the loop's events in one process, for the timing benchmark:
    with LAMOST_MOUNT_TRACE=DIR each node keeps (event, sample, monotonic ns) of its
    first TRACE_SAMPLES events and writes them to DIR/<node>-<pid>.json at exit."""

    LIMIT = 200_000

    def __init__(self, name):
        self.dir = os.environ.get('LAMOST_MOUNT_TRACE')
        self.name = name
        self.events = [] if self.dir else None

    def __call__(self, event, idx):
        ev = self.events
        if ev is not None and len(ev) < self.LIMIT:
            ev.append((event, idx, time.monotonic_ns()))

    def write(self):
        if self.events:
            import json
            path = os.path.join(self.dir, f'{self.name}-{os.getpid()}.json')
            with open(path, 'w', encoding='utf-8') as fh:
                json.dump(self.events, fh)

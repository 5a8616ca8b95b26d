"""Recorder node: subscribes to the evaluation topics and scores a graph run.

Used in-process by the launcher. Messages are taken serialised (``raw=True``)
so the callbacks stay cheap while the loop runs; they are deserialised once at
the end and joined by sample index, then scored by lamost_mount.metrics exactly
as the offline simulator scores its traces.
"""
import threading

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, Vector3Stamped, WrenchStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from ..metrics import compute_metrics
from .common import DIAG_QOS, RECORD_QOS, TOPICS, SampleClock

RECORDED = {
    'truth': JointState,
    'truth_acceleration': AccelStamped,
    'truth_disturbance': WrenchStamped,
    'reference': JointState,
    'observer_acceleration': AccelStamped,
    'observer_disturbance': WrenchStamped,
    'applied_voltage': Vector3Stamped,
}


def _value(key, msg):
    if key == 'truth':
        return msg.position[0]
    if key == 'reference':
        return msg.position[0]
    if key.endswith('acceleration'):
        return msg.accel.angular.z
    if key.endswith('disturbance'):
        return msg.wrench.torque.z
    return msg.vector.x


class RecorderNode(Node):
    """Collects the evaluation topics of one run."""

    def __init__(self, rate_hz, **kwargs):
        super().__init__('lamost_mount_recorder', **kwargs)
        self.sclock = SampleClock(rate_hz)
        self.raw = {key: [] for key in RECORDED}
        self.lock = threading.Lock()
        self.last_truth = -1
        self.diagnostics = {}
        for key, mtype in RECORDED.items():
            self.create_subscription(mtype, TOPICS[key], self._make_cb(key), RECORD_QOS,
                                     raw=True)
        self.create_subscription(DiagnosticArray, TOPICS['diagnostics'], self._on_diag,
                                 DIAG_QOS)
        self._truth_count = 0

    def _make_cb(self, key):
        store = self.raw[key]
        if key == 'truth':
            def cb(data):
                store.append(data)
                self._truth_count += 1
            return cb
        return store.append

    def _on_diag(self, msg):
        for st in msg.status:
            with self.lock:
                self.diagnostics[st.name] = {kv.key: kv.value for kv in st.values}

    def truth_samples(self):
        return self._truth_count

    def plant_status(self):
        with self.lock:
            return dict(self.diagnostics.get('lamost_mount/plant', {}))

    def series(self):
        """{key: {sample index: value}} of everything recorded so far."""
        out = {}
        for key, mtype in RECORDED.items():
            table = {}
            for data in list(self.raw[key]):
                msg = deserialize_message(data, mtype)
                table[self.sclock.index(msg.header.stamp)] = _value(key, msg)
            out[key] = table
        return out

    def score(self, settle_s, n_expected=None):
        """Metrics over the samples present on every recorded topic."""
        s = self.series()
        common = set(s['truth'])
        for table in s.values():
            common &= set(table)
        idx = np.array(sorted(common), dtype=int)
        if idx.size == 0:
            raise RuntimeError('no complete sample recorded')
        col = {k: np.array([s[k][i] for i in idx]) for k in s}
        t = idx * self.sclock.ts
        m = compute_metrics(t, col['truth'] - col['reference'], col['truth_disturbance'],
                            col['observer_disturbance'], col['truth_acceleration'],
                            col['observer_acceleration'], col['applied_voltage'], settle_s)
        m['samples_recorded'] = int(idx.size)
        if n_expected is not None:
            m['samples_missing'] = int(max(0, n_expected - len(s['truth'])))
        return m, idx, col

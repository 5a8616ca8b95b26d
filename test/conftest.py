"""Shared fixtures: isolated ROS domains, a probe node, node processes, and a /proc
scan for leftover node processes; the unit / ros markers by folder."""
import os
import random
import time

import pytest

# the test process's own probes discover like the nodes under test: localhost only
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

_used = set()


def fresh_domain():
    """A ROS_DOMAIN_ID not used by another test of this session."""
    rng = random.SystemRandom()
    while True:
        d = rng.randint(110, 230)
        if d not in _used:
            _used.add(d)
            return d


def ros_env(domain):
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def node_processes(domain):
    """PIDs of lamost_mount node processes running on ROS domain ``domain``."""
    found = []
    for pid in os.listdir('/proc'):
        if not pid.isdigit():
            continue
        try:
            with open(f'/proc/{pid}/cmdline', 'rb') as fh:
                cmd = fh.read().decode(errors='replace')
            if 'lamost_mount.ros.' not in cmd and '/lib/lamost_mount/' not in cmd:
                continue
            with open(f'/proc/{pid}/environ', 'rb') as fh:
                env = fh.read().split(b'\0')
            with open(f'/proc/{pid}/stat', 'rb') as fh:
                state = fh.read().split(b')')[-1].split()[0]
        except OSError:
            continue
        if state != b'Z' and f'ROS_DOMAIN_ID={domain}'.encode() in env:
            found.append(int(pid))
    return found


class Probe:
    """An rclpy node in its own context on a given domain, for graph queries."""

    def __init__(self, domain):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('test_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_for(self, predicate, timeout, what):
        """Poll the graph (spinning) until predicate() is true."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return
            self.executor.spin_once(timeout_sec=0.05)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def wait_future(self, future, timeout=10.0):
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), 'service call timed out'
        return future.result()

    def close(self):
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def domain():
    return fresh_domain()


@pytest.fixture
def probe(domain):
    p = Probe(domain)
    yield p
    p.close()


@pytest.fixture
def context():
    """An rclpy context of its own (a fresh domain) for nodes made in the test's
    process; shut down after the test."""
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=fresh_domain())
    yield ctx
    rclpy.try_shutdown(context=ctx)


def pytest_collection_modifyitems(items):
    """test/unit: pure (``pytest -m unit``, no DDS); test/ros: the real nodes (``ros``)."""
    for item in items:
        folder = os.path.basename(os.path.dirname(str(item.fspath)))
        if folder in ('unit', 'ros'):
            item.add_marker(getattr(pytest.mark, folder))


def pytest_sessionstart(session):
    """The loop's kernels compiled into their on-disk cache before any test starts a
    node (a node that compiles them itself starts seconds late); the same
    interpreter and package the node processes use."""
    from lamost_mount.core.loop.warm import warm_in_subprocess
    warm_in_subprocess()

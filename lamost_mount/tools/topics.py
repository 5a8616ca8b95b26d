"""lamost-mount-topics: list the graph's topics with types and measure their rates.

What ``ros2 topic list -t`` and ``ros2 topic hz`` show, for machines without
ros2cli. Rates are computed as ros2topic's hz does: from the receipt times of
the messages in the window, rate = 1 / mean(period), with min, max and standard
deviation of the periods.

Discovery is localhost-only unless ROS_AUTOMATIC_DISCOVERY_RANGE is set, as
for the graphs the launcher starts.

Usage: ``lamost-mount-topics --domain-id 42 --hz 3``
"""
import argparse
import json
import os
import sys
import time

HIDDEN = ('/rosout', '/parameter_events')


def rate_stats(times_ns):
    """ros2topic hz statistics of receipt times [ns]: dict or None (< 2 samples)."""
    n = len(times_ns)
    if n < 2:
        return None
    periods = [(b - a) / 1e9 for a, b in zip(times_ns, times_ns[1:])]
    mean = (times_ns[-1] - times_ns[0]) / 1e9 / (n - 1)
    var = sum((p - mean) ** 2 for p in periods) / len(periods)
    return {'rate_hz': 1.0 / mean if mean > 0 else float('inf'), 'min_s': min(periods),
            'max_s': max(periods), 'std_dev_s': var ** 0.5, 'window': n}


def list_topics(node, include_hidden=False):
    """[(name, [types], publishers, subscribers)] sorted by name."""
    out = []
    for name, types in sorted(node.get_topic_names_and_types()):
        if not include_hidden and name in HIDDEN:
            continue
        out.append((name, types, node.count_publishers(name), node.count_subscribers(name)))
    return out


def measure_rates(node, executor, topics, seconds):
    """Receipt-time rate statistics of each (name, type string) over ``seconds``."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from ..ros.messages import message_class

    times = {}
    subs = []
    for name, type_name in topics:
        try:
            mtype = message_class(type_name)
        except (AttributeError, ModuleNotFoundError, ValueError):
            continue
        infos = node.get_publishers_info_by_topic(name)
        reliable = infos and all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                                 for i in infos)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE if reliable
                         else ReliabilityPolicy.BEST_EFFORT)
        stamps = times.setdefault(name, [])
        subs.append(node.create_subscription(
            mtype, name, lambda _msg, s=stamps: s.append(time.monotonic_ns()), qos,
            raw=True))
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
    for s in subs:
        node.destroy_subscription(s)
    return {name: rate_stats(ts) for name, ts in times.items()}


def main(argv=None):
    ap = argparse.ArgumentParser(prog='lamost-mount-topics', description=__doc__.split('\n')[0])
    ap.add_argument('--domain-id', type=int, help='ROS_DOMAIN_ID to inspect')
    ap.add_argument('--wait', type=float, default=2.0,
                    help='discovery time [s]; then until the graph is stable for 1 s')
    ap.add_argument('--hz', type=float, default=0.0, metavar='S',
                    help='also measure each topic rate over S seconds')
    ap.add_argument('--all', action='store_true', help='include /rosout, /parameter_events')
    ap.add_argument('--json', action='store_true', help='machine-readable output')
    args = ap.parse_args(argv)
    if args.domain_id is not None:
        os.environ['ROS_DOMAIN_ID'] = str(args.domain_id)
    # the launcher's graphs discover on localhost only; look where they are
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init(args=[])
    node = rclpy.create_node('lamost_mount_topics')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    try:
        # discovery: at least --wait seconds, then until the graph is stable for 1 s
        start = time.monotonic()
        seen, stable_since = None, start
        while True:
            ex.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            current = sorted(node.get_topic_names_and_types())
            if current != seen:
                seen, stable_since = current, now
            if now - start >= args.wait and (now - stable_since >= 1.0
                                             or now - start >= args.wait + 10.0):
                break
        topics = list_topics(node, args.all)
        rates = {}
        if args.hz > 0:
            rates = measure_rates(node, ex, [(n, t[0]) for n, t, _, _ in topics], args.hz)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if args.json:
        print(json.dumps([{'name': n, 'types': t, 'publishers': p, 'subscribers': s,
                           'hz': rates.get(n)} for n, t, p, s in topics], indent=2))
        return 0
    for name, types, pubs, subs in topics:
        line = f'{name} [{", ".join(types)}]  pub {pubs} sub {subs}'
        r = rates.get(name)
        if r:
            line += (f'  average rate {r["rate_hz"]:.3f} Hz, min {r["min_s"]:.6f} s, '
                     f'max {r["max_s"]:.6f} s, std dev {r["std_dev_s"]:.6f} s, '
                     f'window {r["window"]}')
        print(line)
    return 0


if __name__ == '__main__':
    sys.exit(main())

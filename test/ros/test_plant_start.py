"""When the plant starts: its graph held still, and - resumed from a checkpoint -
every reader of the applied voltages matched before the replay sends them."""
import time


def _plant(ctx, **params):
    from rclpy.parameter import Parameter
    from lamost_mount.ros.plant_node import PlantNode
    return PlantNode(context=ctx, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()])


def _checkpoint(path):
    from lamost_mount.core.config import Scenario
    from lamost_mount.core.loop.checkpoint import save_checkpoint, snapshot
    from lamost_mount.core.loop.drive import DrivePath
    drive = DrivePath(Scenario(mode='lockstep'))
    drive.apply(0.0)
    save_checkpoint(path, snapshot(drive.state()))


def _graph(node, applied_matched, applied_known):
    """The counts _graph_settled reads, as a graph would give them."""
    node.pub_enc.get_subscription_count = lambda: 1
    node.count_publishers = lambda topic: 1
    node.pub_app.get_subscription_count = lambda: applied_matched
    node.count_subscribers = lambda topic: applied_known


def _settles_within(node, seconds):
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        if node._graph_settled():
            return True
        time.sleep(0.02)
    return False


def test_resumed_plant_waits_for_every_reader_of_the_applied_voltages(context, tmp_path):
    from lamost_mount.ros.plant_node import START_SETTLE_S
    path = str(tmp_path / 'plant.ckpt')
    _checkpoint(path)
    node = _plant(context, mode='lockstep', checkpoint_file=path)
    try:
        assert node.resume is not None and node.drive.k == 1
        _graph(node, applied_matched=1, applied_known=2)   # one known, not yet matched
        assert not _settles_within(node, 3 * START_SETTLE_S)
        _graph(node, applied_matched=2, applied_known=2)
        assert _settles_within(node, 3 * START_SETTLE_S)
    finally:
        node.destroy_node()


def test_fresh_plant_does_not_wait_for_readers_of_the_applied_voltages(context):
    """Without a replay nothing is sent before the start: a reader that matches
    later misses no voltage, and a foreign graph need not read them at all."""
    from lamost_mount.ros.plant_node import START_SETTLE_S
    node = _plant(context, mode='lockstep')
    try:
        assert node.resume is None
        _graph(node, applied_matched=0, applied_known=1)
        assert _settles_within(node, 3 * START_SETTLE_S)
    finally:
        node.destroy_node()

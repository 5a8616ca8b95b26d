"""All three nodes in one process (ROS 2 composition style), one executor.

    python -m lamost_mount.nodes.container --ros-args --params-file config/default.yaml

They stay separate ROS nodes talking over the same topics; only the process
boundary goes (and with it one scheduler wake-up per hop). The launcher uses it
with ``--container``.
"""
import signal
import sys

from ..scenario import ConfigError


def main(args=None):
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from .controller_node import ControllerNode
    from .observer_node import ObserverNode
    from .plant_node import PlantNode

    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    nodes = []
    code = 0
    try:
        for cls in (ObserverNode, ControllerNode, PlantNode):
            nodes.append(cls())
        executor = SingleThreadedExecutor()
        for n in nodes:
            executor.add_node(n)
        try:
            executor.spin()
        except Exception:  # noqa: BLE001 - shutdown race, as in run_node
            if rclpy.ok():
                raise
    except ConfigError as exc:
        print(f'[container] refused configuration: {exc}', file=sys.stderr, flush=True)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for n in nodes:
            try:
                n.close()
            except Exception:  # noqa: BLE001
                pass
            n.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())

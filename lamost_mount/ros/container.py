"""All three nodes in one process (ROS 2 composition style), one runner.

    python -m lamost_mount.ros.container --ros-args --params-file config/default.yaml

They stay separate ROS nodes talking over the same topics; only the process
boundary goes (and with it one scheduler wake-up per hop). The launcher uses it
with ``--container``.
"""
import sys

from .controller_node import ControllerNode
from .observer_node import ObserverNode
from .plant_node import PlantNode
from .runtime import run_nodes


def main(args=None):
    return run_nodes([ObserverNode, ControllerNode, PlantNode], args, 'container')


if __name__ == '__main__':
    sys.exit(main())

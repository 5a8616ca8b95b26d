"""ament_python package lamost_mount (also a plain pip-installable package).

On a ROS 2 install, ``colcon build`` puts the node executables in
lib/lamost_mount (setup.cfg) so that ``ros2 run lamost_mount plant`` finds
them. ``pip install .`` puts the same entry points on PATH.
"""
from glob import glob

from setuptools import find_packages, setup

package_name = 'lamost_mount'

NODES = ['plant', 'observer', 'controller']

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.json')
         + glob('config/*.xml')),
        ('share/' + package_name + '/config/sweeps', glob('config/sweeps/*.yaml')),
    ],
    python_requires='>=3.10',
    install_requires=['setuptools', 'numpy', 'numba', 'pyyaml', 'astropy', 'dask', 'distributed',
                      'foxglove-sdk'],
    extras_require={
        # ROS 2 Jazzy from PyPI wheels, for machines without a ROS 2 install.
        # On a ROS 2 install these come from the distribution instead.
        'pypi-ros': ['ros-jazzy-rclpy[fastrtps]', 'ros-jazzy-common-interfaces'],
        'plot': ['matplotlib'],
        'record': ['mcap', 'mcap-ros2-support'],
        'design': ['control'],
        'test': ['pytest', 'pytest-timeout', 'ruff', 'mypy', 'hypothesis', 'matplotlib', 'mcap',
                 'mcap-ros2-support', 'colcon-core', 'colcon-ros', 'colcon-bash',
                 'colcon-package-information', 'websockets', 'control'],
    },
    zip_safe=True,
    maintainer='lamost_mount developers',
    maintainer_email='lamost-mount@example.com',
    description='LAMOST azimuth mount servo emulation: adaptive observer + HOSM, rclpy nodes',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            # the nodes, as `ros2 run lamost_mount <name>` finds them ...
            *[f'{n} = lamost_mount.ros.{n}_node:main' for n in NODES],
            # ... and with unambiguous names on PATH
            *[f'lamost-mount-{n} = lamost_mount.ros.{n}_node:main' for n in NODES],
            'lamost-mount-sim = lamost_mount.tools.offline.sim:main',
            'lamost-mount-night = lamost_mount.tools.offline.night:main',
            'lamost-mount-launch = lamost_mount.tools.launch.cli:main',
            'lamost-mount-topics = lamost_mount.tools.inspection.topics:main',
            'lamost-mount-foxglove = lamost_mount.tools.inspection.foxglove_view:main',
            'lamost-mount-param = lamost_mount.tools.inspection.param:main',
            'lamost-mount-recover = lamost_mount.tools.inspection.recover:main',
            'lamost-mount-plot = lamost_mount.tools.offline.plot:main',
            'lamost-mount-bench = lamost_mount.tools.bench.cli:main',
            'lamost-mount-bench-core = lamost_mount.tools.bench.core_speed:main',
            'lamost-mount-bench-fast = lamost_mount.tools.bench.fast_loop:main',
            'lamost-mount-bench-graph = lamost_mount.tools.bench.graph_speed:main',
            'lamost-mount-soak = lamost_mount.tools.bench.soak:main',
            'lamost-mount-sweep = lamost_mount.tools.offline.sweep:main',
            'lamost-mount-design = lamost_mount.tools.offline.design:main',
        ],
    },
)

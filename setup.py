"""Install hexapod_ros with colcon (ament_python) or with pip into a virtual environment."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'hexapod_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
        (f'share/{PACKAGE}/urdf', glob('urdf/*.xacro')),
    ],
    python_requires='>=3.10',
    install_requires=['setuptools', 'numpy', 'mujoco', 'xacro', 'yourdfpy'],
    extras_require={'test': ['pytest', 'hypothesis']},
    zip_safe=True,
    maintainer='hexapod_ros developers',
    maintainer_email='hexapod-ros@example.com',
    description='A 3-DOF-per-leg hexapod that walks on ROS 2 Jazzy and MuJoCo.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'teleop_node = hexapod_ros.nodes.teleop_node:main',
            'gait_node = hexapod_ros.nodes.gait_node:main',
            'ik_node = hexapod_ros.nodes.ik_node:main',
            'joint_publisher_node = hexapod_ros.nodes.joint_publisher_node:main',
            'sim_node = hexapod_ros.nodes.sim_node:main',
            'hexapod_bringup = hexapod_ros.bringup:main',
            'keyboard_teleop = hexapod_ros.nodes.keyboard_teleop:main',
            'hexapod_demo = hexapod_ros.demo:main',
            'hexapod_benchmark = hexapod_ros.benchmark:main',
        ],
    },
)

"""Start the hexapod: teleop, gait, IK, joint publisher and the MuJoCo simulation.

Usage::

    ros2 launch hexapod_ros hexapod.launch.py headless:=true
    ros2 launch hexapod_ros hexapod.launch.py headless:=false            # MuJoCo viewer
    ros2 launch hexapod_ros hexapod.launch.py \\
        gains_file:=$(ros2 pkg prefix hexapod_ros)/share/hexapod_ros/config/stiff_gains.yaml

Arguments:
    headless: ``true`` (default) runs the physics without a window; ``false`` opens the viewer.
    use_sim_time: ``true`` (default): every node but the sim follows the sim's ``/clock``.
    params_file: parameters of all five nodes (default ``share/hexapod_ros/config/hexapod.yaml``).
    gains_file: optional second file for ``mujoco_sim`` loaded after ``params_file`` (e.g.
        ``config/stiff_gains.yaml``); empty (default) loads none.

The four control nodes are respawned if they die; the simulation is not (restarting the physics
would teleport the robot).  Without ``ros2 launch`` (pip installs), ``hexapod_bringup`` starts
the same five nodes.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.launch_context import LaunchContext
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

PACKAGE = 'hexapod_ros'
RESPAWN_DELAY = 2.0  # [s] before a died control node is started again


def _sim_node(context: LaunchContext) -> list[Node]:
    """The MuJoCo node, with ``gains_file`` appended to its parameter files when one is given."""
    parameters = [LaunchConfiguration('params_file')]
    gains_file = LaunchConfiguration('gains_file').perform(context).strip()
    if gains_file:
        parameters.append(gains_file)
    parameters.append(
        {'headless': ParameterValue(LaunchConfiguration('headless'), value_type=bool)}
    )
    return [
        Node(
            package=PACKAGE,
            executable='sim_node',
            name='mujoco_sim',
            output='screen',
            emulate_tty=True,
            parameters=parameters,
        )
    ]


def generate_launch_description() -> LaunchDescription:
    """Declare the arguments and the five nodes."""
    params_file = LaunchConfiguration('params_file')
    use_sim_time = ParameterValue(LaunchConfiguration('use_sim_time'), value_type=bool)
    control_parameters = [params_file, {'use_sim_time': use_sim_time}]

    arguments = [
        DeclareLaunchArgument(
            'headless',
            default_value='true',
            choices=['true', 'false'],
            description='Run MuJoCo without a window (false opens the viewer; needs a display).',
        ),
        DeclareLaunchArgument(
            'use_sim_time',
            default_value='true',
            choices=['true', 'false'],
            description='Control nodes follow /clock published by the simulation.',
        ),
        DeclareLaunchArgument(
            'params_file',
            default_value=PathJoinSubstitution(
                [FindPackageShare(PACKAGE), 'config', 'hexapod.yaml']
            ),
            description='Parameter file for all five nodes.',
        ),
        DeclareLaunchArgument(
            'gains_file',
            default_value='',
            description='Optional extra parameter file for mujoco_sim, loaded after params_file '
            '(e.g. share/hexapod_ros/config/stiff_gains.yaml).',
        ),
    ]

    control_nodes = [
        Node(
            package=PACKAGE,
            executable='teleop_node',
            name='teleop',
            output='screen',
            emulate_tty=True,
            parameters=control_parameters,
            respawn=True,
            respawn_delay=RESPAWN_DELAY,
        ),
        Node(
            package=PACKAGE,
            executable='gait_node',
            name='gait',
            output='screen',
            emulate_tty=True,
            parameters=control_parameters,
            respawn=True,
            respawn_delay=RESPAWN_DELAY,
        ),
        Node(
            package=PACKAGE,
            executable='ik_node',
            name='ik',
            output='screen',
            emulate_tty=True,
            parameters=control_parameters,
            respawn=True,
            respawn_delay=RESPAWN_DELAY,
        ),
        Node(
            package=PACKAGE,
            executable='joint_publisher_node',
            name='joint_publisher',
            output='screen',
            emulate_tty=True,
            parameters=control_parameters,
            respawn=True,
            respawn_delay=RESPAWN_DELAY,
        ),
    ]

    return LaunchDescription([*arguments, OpaqueFunction(function=_sim_node), *control_nodes])

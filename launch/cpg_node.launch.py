"""
Launch ``cpg_node`` with a parameters file, a robot map and a namespace.

    ros2 launch cpg_gait cpg_node.launch.py
    ros2 launch cpg_gait cpg_node.launch.py robot_file:=walker_boom namespace:=left_rig
    ros2 launch cpg_gait cpg_node.launch.py params_file:=/path/to/my_params.yaml

``params_file`` defaults to the package's ``config/cpg_node.yaml`` (every parameter at its
default; those a robot map names only as comments, so that the map's own win). ``robot_file``
(a robot map name such as ``walker``, or a YAML path; '' = none) is given after the file and
wins over it; ``namespace`` puts the node and its relative topics (``joint_references``,
``joint_commands``, ``gait_phase``, ...) under it.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    """Return the description: the three arguments and the node."""
    share = get_package_share_directory('cpg_gait')
    return LaunchDescription([
        DeclareLaunchArgument(
            'params_file', default_value=os.path.join(share, 'config', 'cpg_node.yaml'),
            description='cpg_node parameters YAML'),
        DeclareLaunchArgument(
            'robot_file', default_value='',
            description="robot map: a name in config/robots (e.g. walker) or a path; '' none"),
        DeclareLaunchArgument(
            'namespace', default_value='', description='namespace of the node and topics'),
        Node(
            package='cpg_gait',
            executable='cpg_node',
            name='cpg_node',
            namespace=LaunchConfiguration('namespace'),
            output='screen',
            # a string even when empty or numeric-looking (robot_file:=2 is the map '2')
            parameters=[LaunchConfiguration('params_file'),
                        {'robot_file': ParameterValue(LaunchConfiguration('robot_file'),
                                                      value_type=str)}],
        ),
    ])

"""
The closed loop on dm_control's walker, watched in RViz: one command on a full ROS install.

    ros2 launch cpg_gait walker_demo.launch.py rviz:=true
    ros2 launch cpg_gait walker_demo.launch.py mode:=hung omega:=2.0

Starts

* ``walker_sim`` (MuJoCo; needs ``pip install mujoco dm-control``): the body, ``/clock``,
  ``joint_states``, ``odom``, ``/tf`` (torso in ``odom``) and the URDF on
  ``robot_description``;
* ``cpg_node`` on the simulated clock with the robot map ``walker`` and the walking preset,
  standing until the walk is started (``walk_after`` seconds later, by a ``~/walk`` call);
* ``robot_state_publisher`` with the URDF (``config/urdf/walker.urdf``, generated from the
  MJCF by ``cpg_sim urdf``), on the simulated clock: the legs' TF from ``joint_states``;
* with ``rviz:=true``, RViz with ``config/walker.rviz`` (fixed frame ``odom``).

The pip-only equivalent (no ``launch``, no RViz) is the ``cpg_demo`` console script.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.actions import ExecuteProcess
from launch.actions import TimerAction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Return the description: walker_sim, cpg_node, robot_state_publisher, RViz."""
    share = get_package_share_directory('cpg_gait')
    with open(os.path.join(share, 'config', 'urdf', 'walker.urdf')) as stream:
        urdf = stream.read()
    mode = LaunchConfiguration('mode')
    walk_after = LaunchConfiguration('walk_after')
    return LaunchDescription([
        DeclareLaunchArgument('mode', default_value='boom', description='hung|boom|free'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='simulated seconds per wall second'),
        DeclareLaunchArgument('omega', default_value='3.0', description='hip frequency [rad/s]'),
        DeclareLaunchArgument('hip_amplitude', default_value='0.6981',
                              description='A_h [rad] (0.6981 = 40 deg)'),
        DeclareLaunchArgument('walk_after', default_value='3.0',
                              description='wall seconds of standing before ~/walk true'),
        DeclareLaunchArgument('rviz', default_value='false', description='start RViz'),
        Node(
            package='cpg_gait', executable='walker_sim', name='walker_sim', output='screen',
            parameters=[{'mode': mode,
                         'real_time_factor': LaunchConfiguration('real_time_factor')}],
        ),
        Node(
            package='cpg_gait', executable='cpg_node', name='cpg_node', output='screen',
            parameters=[{
                'use_sim_time': True,
                'robot_file': 'walker_boom',
                'network_file': os.path.join(share, 'config', 'hip_knee_walk.yaml'),
                'omega': LaunchConfiguration('omega'),
                'hip_amplitude': LaunchConfiguration('hip_amplitude'),
                'publish_rate': 1000.0,
                'start_walking': False,
            }],
        ),
        Node(
            package='robot_state_publisher', executable='robot_state_publisher',
            name='robot_state_publisher', output='screen',
            parameters=[{'robot_description': urdf, 'use_sim_time': True}],
        ),
        TimerAction(period=walk_after, actions=[ExecuteProcess(
            cmd=['ros2', 'service', 'call', '/cpg_node/walk', 'std_srvs/srv/SetBool',
                 '{data: true}'], output='screen')]),
        Node(
            package='rviz2', executable='rviz2', name='rviz2', output='screen',
            arguments=['-d', os.path.join(share, 'config', 'walker.rviz')],
            parameters=[{'use_sim_time': True}],
            condition=IfCondition(LaunchConfiguration('rviz')),
        ),
    ])

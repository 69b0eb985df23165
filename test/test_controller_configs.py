"""The ros2_control controller files in config/controllers/ drive the walker's joints."""

from pathlib import Path

from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.robot_map import load_robot_map
import pytest
import yaml

CONTROLLERS = Path(__file__).resolve().parents[1] / 'config' / 'controllers'
#: file stem: (controller name, its type, the topic it takes, cpg_node's parameter for it)
FILES = {
    'walker_forward_position_controller': (
        'forward_position_controller', 'forward_command_controller/ForwardCommandController',
        '/forward_position_controller/commands', 'forward_commands_topic'),
    'walker_joint_trajectory_controller': (
        'joint_trajectory_controller', 'joint_trajectory_controller/JointTrajectoryController',
        '/joint_trajectory_controller/joint_trajectory', 'trajectory_topic'),
}


def _load(stem):
    return yaml.safe_load((CONTROLLERS / f'{stem}.yaml').read_text())


def test_the_directory_holds_exactly_the_two_controllers():
    assert sorted(p.stem for p in CONTROLLERS.glob('*.yaml')) == sorted(FILES)


@pytest.mark.parametrize('stem', sorted(FILES))
def test_controller_names_the_walker_map_joints_in_its_order(stem):
    name, kind, topic, parameter = FILES[stem]
    data = _load(stem)
    manager = data['controller_manager']['ros__parameters']
    assert manager[name] == {'type': kind}
    assert manager['update_rate'] > 0
    assert manager['joint_state_broadcaster']['type'] == \
        'joint_state_broadcaster/JointStateBroadcaster'
    params = data[name]['ros__parameters']
    # Float64MultiArray commands are positional: the controller's order is the map's order.
    assert tuple(params['joints']) == load_robot_map('walker_boom').joint_names
    # the comment's command line uses a parameter cpg_node has, with the controller's topic
    assert parameter in {spec.name for spec in PARAMETERS}
    assert f'{parameter}:={topic}' in (CONTROLLERS / f'{stem}.yaml').read_text()


def test_forward_controller_commands_positions():
    params = _load('walker_forward_position_controller')['forward_position_controller'][
        'ros__parameters']
    assert params['interface_name'] == 'position'


def test_trajectory_controller_takes_moving_trajectory_ends():
    params = _load('walker_joint_trajectory_controller')['joint_trajectory_controller'][
        'ros__parameters']
    assert params['command_interfaces'] == ['position']
    assert set(params['state_interfaces']) == {'position', 'velocity'}
    # the gait's look-aheads end moving; without this Jazzy's controller rejects every one
    assert params['allow_nonzero_velocity_at_trajectory_end'] is True

"""The runnable examples of ``examples/``, each against a real ``cpg_node`` over DDS."""

import math
import os
from pathlib import Path
import re
import subprocess
import sys

from conftest import report
from conftest import TIMEOUT
from conftest import wait_until
import pytest

pytestmark = pytest.mark.ros

EXAMPLES = Path(__file__).resolve().parent.parent / 'examples'


def run_example(name, *args):
    """Run ``examples/<name>`` to its end; return (exit code, stdout)."""
    proc = subprocess.run([sys.executable, str(EXAMPLES / name), *args],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=60, env=dict(os.environ))
    return proc.returncode, proc.stdout


@pytest.fixture
def node(ros, launch_node):
    recorder = ros.recorder('/ex/joint_references')
    process = launch_node('--ros-args', '-r', '__ns:=/ex', '-p', 'omega:=4.0', label='examples')
    recorder.wait_for(1)
    return process


def test_echo_prints_the_references(node):
    code, out = run_example('echo_references.py', '--topic', '/ex/joint_references',
                            '--count', '3')
    assert code == 0, out
    lines = [line for line in out.splitlines() if 'rad/s' in line]
    assert len(lines) == 3 and all('knee_a' in line and 'hip' in line for line in lines)


def test_gait_follower_tracks_a_simulated_joint(node):
    code, out = run_example('gait_follower.py', '--topic', '/ex/joint_references',
                            '--count', '300')
    assert code == 0, out
    assert '300 references received' in out, out
    errors = {}
    for line in out.splitlines():
        match = re.match(r'(\S+): tracking error RMS ([0-9.]+) rad .* max ([0-9.]+) rad', line)
        if match:
            errors[match[1]] = (float(match[2]), float(match[3]))
    assert set(errors) == {'knee_a', 'hip', 'knee_b'}, out
    # The PD law (kp 2500, kd 100) follows the 8 rad/s knees of omega = 4 within a degree or
    # two; a joint that did not move at all would be off by the knee's amplitude, ~0.5 rad.
    for name, (rms, worst) in errors.items():
        report(f'gait_follower {name} tracking RMS / max [rad]', f'{rms:.4f} / {worst:.4f}')
        assert 0.0 < rms < 0.05 and worst < 0.2, (name, out)


def test_set_parameter_changes_and_refuses(node):
    code, out = run_example('set_parameter.py', 'transition_time', '0.5', '--node',
                            '/ex/cpg_node')
    assert code == 0 and 'set transition_time = 0.5' in out, out
    wait_until(lambda: 'transition_time 0.5' in node.stderr, TIMEOUT, 'the change logged')
    code, out = run_example('set_parameter.py', 'omega', '2', '--node', '/ex/cpg_node')
    assert code == 1 and 'refused' in out, out


def test_kick_is_applied(node):
    code, out = run_example('kick.py', 'knee_b', '--velocity', '0.3', '--node',
                            '/ex/cpg_node')
    assert code == 0, out
    wait_until(lambda: 'perturbation applied' in node.stderr, TIMEOUT, 'the kick applied')


def test_kick_refused_exits_1_with_the_reason(node):
    code, out = run_example('kick.py', 'ankle', '--velocity', '0.3', '--node', '/ex/cpg_node')
    assert code == 1 and 'kick refused' in out and 'ankle' in out, out
    wait_until(lambda: 'perturbation refused' in node.stderr, TIMEOUT, 'the refusal logged')


def test_walk_stops_and_starts_the_gait(node):
    code, out = run_example('walk.py', 'false', '--node', '/ex/cpg_node')
    assert code == 0 and 'standing: ok' in out, out
    code, out = run_example('walk.py', 'true', '--node', '/ex/cpg_node')
    assert code == 0 and 'walking: ok' in out, out
    code, out = run_example('walk.py', 'true', '--node', '/nobody/cpg_node', '--timeout', '1')
    assert code == 1 and 'no service' in out, out


@pytest.fixture
def cmd_vel_node(ros, launch_node):
    """Start a node that takes its speed from cmd_vel, in ``/exs``."""
    recorder = ros.recorder('/exs/joint_references')
    # a long timeout: a starved sender must not make the node stand before the stop comes
    process = launch_node('--ros-args', '-r', '__ns:=/exs', '-p', 'cmd_vel_enabled:=true',
                          '-p', 'cmd_vel_timeout:=60.0', label='examples-cmd-vel')
    recorder.wait_for(1)
    return process, recorder


@pytest.fixture
def touchdown_node(ros, launch_node):
    """Start a node that resets its phase on touchdowns (gain 1), in ``/ext``."""
    recorder = ros.recorder('/ext/joint_references')
    process = launch_node('--ros-args', '-r', '__ns:=/ext', '-p', 'omega:=4.0',
                          '-p', 'phase_reset_gain:=1.0', label='examples-touchdown')
    recorder.wait_for(1)
    return process


def standing(recorder):
    """Return whether the last reference is the posture: every velocity exactly 0."""
    last = recorder.last()
    return last is not None and all(v == 0.0 for v in last.velocity)


def test_cmd_vel_walks_at_a_speed_then_stops(cmd_vel_node):
    process, recorder = cmd_vel_node
    code, out = run_example('cmd_vel.py', '0.5', '--duration', '1', '--topic', '/exs/cmd_vel')
    assert code == 0, out
    assert 'x 0.5 m/s' in out and 'sent 0 m/s: stop' in out, out
    wait_until(lambda: 'cmd_vel 0.5 m/s' in process.stderr, TIMEOUT, 'the speed taken')
    wait_until(lambda: 'cmd_vel 0 m/s' in process.stderr, TIMEOUT, 'the stop taken')
    wait_until(lambda: standing(recorder), TIMEOUT, 'the standing posture')


def test_touchdown_moves_the_phase(touchdown_node):
    process = touchdown_node
    code, out = run_example('touchdown.py', 'leg_b', '--namespace', '/ext')
    assert code == 0 and 'touchdown 1 of leg_b sent on /ext/touchdown/leg_b' in out, out
    wait_until(lambda: 'touchdown leg_b: phase moved by' in process.stderr, TIMEOUT,
               'the phase reset')


def test_diagnostics_echo_prints_the_nodes_status(node):
    code, out = run_example('diagnostics_echo.py', '--count', '2', '--node', '/ex/cpg_node')
    assert code == 0, out
    heads = [line for line in out.splitlines() if line.startswith('/ex/cpg_node: ')]
    assert len(heads) == 2, out
    assert all(line.split(': ')[1].split()[0] in ('OK', 'WARN') for line in heads), out
    assert 'achieved_rate_hz=' in out and 'state=walking' in out, out


@pytest.fixture
def robot_node(ros, launch_node):
    """Start a node with the walker's robot map and both controller topics, in ``/exr``."""
    recorder = ros.recorder('/exr/joint_commands')
    process = launch_node('--ros-args', '-r', '__ns:=/exr', '-p', 'robot_file:=walker_boom',
                          '-p', 'forward_commands_topic:=commands',
                          '-p', 'trajectory_topic:=joint_trajectory', label='examples-robot')
    recorder.wait_for(1)
    return process


WALKER_JOINTS = ['right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle']


def test_forward_commands_consumer_reads_the_maps_joints(robot_node):
    code, out = run_example('forward_commands.py', '--topic', '/exr/commands',
                            '--names-topic', '/exr/joint_commands', '--count', '3')
    assert code == 0, out
    lines = [line for line in out.splitlines() if line.startswith('6 positions: ')]
    assert len(lines) == 3, out
    for line in lines:
        names = [word.split()[0] for word in line[len('6 positions: '):].split(', ')]
        degrees = [float(word.split()[1]) for word in line[len('6 positions: '):].split(', ')]
        assert names == WALKER_JOINTS and all(math.isfinite(d) for d in degrees), line
        # the walker map's limits: ankles within +-45 deg, knees within -150 .. 0 deg
        assert all(abs(d) <= 45.0 for d in degrees[2::3]), line
        assert all(-150.0 <= d <= 0.0 for d in degrees[1::3]), line


def test_trajectory_consumer_reads_the_look_ahead(robot_node):
    code, out = run_example('trajectory.py', '--topic', '/exr/joint_trajectory', '--count', '2')
    assert code == 0, out
    heads = [line for line in out.splitlines() if 'points over' in line]
    assert len(heads) == 2, out
    for line in heads:
        assert '10 points over 0.1 s for ' + ', '.join(WALKER_JOINTS) in line, out
    assert out.count('  first: ') == 2 and out.count('  last: ') == 2, out

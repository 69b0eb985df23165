"""The runnable examples of ``examples/``, each against a real ``cpg_node`` over DDS."""

import os
from pathlib import Path
import subprocess
import sys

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


def test_gait_follower_tracks_by_name(node):
    code, out = run_example('gait_follower.py', '--topic', '/ex/joint_references',
                            '--duration', '2')
    assert code == 0, out
    assert 'references received' in out and 'hip:' in out and 'knee_b:' in out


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

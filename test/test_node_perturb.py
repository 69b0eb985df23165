"""
The ``~/perturb`` service of a ``cpg_node`` process, called over real DDS.

The request is a ``SetParametersAtomically`` form of the perturbation message (``name``,
``position``, ``velocity``); the answer says whether the kick was applied and why not. What
the answer says is checked against the published references: an accepted kick shows as a
jump of exactly its size, a refused one leaves the gait exactly on the core's trajectory.
"""

import time

from conftest import NodeLauncher
from conftest import TIMEOUT
from conftest import wait_until
import numpy as np
import pytest
from test_node import check_messages
from test_node import EXACT
from test_node import HIP_AMPLITUDE
from test_node import KNEE_B
from test_node import residuals
from test_node import start

pytestmark = pytest.mark.ros

NAMESPACE = '/perturb_srv'


@pytest.fixture(scope='module')
def perturb(ros, launch_module):
    """Start one node; return (process, recorder, client of its ~/perturb)."""
    from rcl_interfaces.srv import SetParametersAtomically
    process, recorder = start(ros, launch_module, NAMESPACE, '-p', 'omega:=4.0')
    client = ros.node.create_client(SetParametersAtomically, f'{NAMESPACE}/cpg_node/perturb')
    if not client.wait_for_service(timeout_sec=TIMEOUT):
        pytest.fail(f'no service {NAMESPACE}/cpg_node/perturb within {TIMEOUT:g} s')
    return process, recorder, client


@pytest.fixture(scope='module')
def launch_module(tmp_path_factory):
    """Return a NodeLauncher whose processes end with this module (clean exit checked)."""
    launcher = NodeLauncher(tmp_path_factory.mktemp('perturb'))
    yield launcher
    launcher.close()


def call(ros, client, **fields):
    """Call ~/perturb with ``fields`` (name, position, velocity); return its result."""
    from rcl_interfaces.srv import SetParametersAtomically
    from rclpy.parameter import Parameter
    request = SetParametersAtomically.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in fields.items()])
    return ros.result(client.call_async(request), what='the ~/perturb answer').result


def around(ros, perturb, **fields):
    """Call ~/perturb between two stretches of references; return (result, window)."""
    _, recorder, client = perturb
    since = time.monotonic()
    wait_until(lambda: len(recorder.items(since=since)) >= 5, TIMEOUT, 'references before')
    result = call(ros, client, **fields)
    answered = time.monotonic()
    wait_until(lambda: len(recorder.items(since=answered)) >= 5, TIMEOUT, 'references after')
    window = recorder.messages(since=since)
    check_messages(window)
    return result, window


def test_an_accepted_kick_is_applied_and_answered(ros, perturb):
    result, window = around(ros, perturb, name=['knee_b'], velocity=[0.35])
    assert result.successful, result.reason
    assert 'perturbation applied' in result.reason and 'knee_b' in result.reason
    res = residuals(window, 4.0, HIP_AMPLITUDE)
    jumps = np.flatnonzero(np.abs(res).max(axis=1) > 1e-4)
    assert len(jumps) == 1, f'expected one kicked tick, got {jumps}'
    kick = np.zeros(6)
    kick[3 + KNEE_B] = 0.35
    exact = residuals(window, 4.0, HIP_AMPLITUDE, kicks={jumps[0]: kick})
    assert np.abs(exact).max() < EXACT
    assert 'perturbation applied' in perturb[0].stderr


@pytest.mark.parametrize('fields, why', [
    ({'name': ['knee_b'], 'velocity': [2.5]}, 'knee_b'),  # beyond max_perturbation_velocity
    ({'name': ['ankle'], 'velocity': [0.1]}, 'ankle'),
    ({'name': ['knee_b'], 'speed': [0.1]}, 'unknown field'),
    ({'name': ['knee_b'], 'velocity': [1]}, 'array of doubles'),
], ids=['too-large', 'unknown-joint', 'unknown-field', 'integers'])
def test_a_refused_kick_changes_nothing_and_says_why(ros, perturb, fields, why):
    result, window = around(ros, perturb, **fields)
    assert not result.successful
    assert why in result.reason, result.reason
    assert np.abs(residuals(window, 4.0, HIP_AMPLITUDE)).max() < EXACT
    assert 'perturbation refused' in perturb[0].stderr  # the log is throttled: one a second

"""``cpg_demo`` over real DDS: one command starts the loop, the walker walks, Ctrl-C ends it."""

import math
import os
from pathlib import Path
import re
import signal
import sys

from conftest import report
from conftest import TIMEOUT, wait_until
import pytest

pytest.importorskip('mujoco')
pytestmark = [pytest.mark.ros, pytest.mark.slow]

CPG_DEMO = Path(sys.executable).parent / 'cpg_demo'


def stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_cpg_demo_walks_the_walker_and_stops_everything_on_sigint(ros, launch_node):
    from nav_msgs.msg import Odometry
    odom = ros.recorder('odom', Odometry)
    # half real time, as the loop test: two nodes at 1 kHz on a shared 2-core machine
    demo = launch_node('--real-time-factor', '0.5', executable=CPG_DEMO, label='cpg_demo')
    wait_until(lambda: 'walking (~/walk true)' in demo.output, 6 * TIMEOUT,
               'the demo to start the walk')
    first = odom.messages()[-1]
    wait_until(lambda: stamp(odom.messages()[-1]) > stamp(first) + 8.0, 6 * TIMEOUT,
               '8 s of simulated walking')
    last = odom.messages()[-1]
    advance = last.pose.pose.position.x - first.pose.pose.position.x
    elapsed = stamp(last) - stamp(first)
    predicted = 2 * 0.95 * math.sin(math.radians(20.0)) * 3.0 / math.pi  # m/s at the defaults
    report('cpg_demo (boom, omega 3, A_h 40 deg): torso speed over DDS',
           f'{advance / elapsed:.3f} m/s ({100 * advance / elapsed / predicted:.0f} % of '
           f'the predicted {predicted:.3f})')
    # forward, more than one step (the speed, in simulated time, is the report's figure: a
    # loaded machine starves the loop and the walker falls behind the prediction)
    assert advance > 0.5, (advance, elapsed, demo.output)
    assert last.pose.pose.position.z > 1.0
    pids = {name: int(pid) for name, pid in
            re.findall(r'started (\w+) \(pid (\d+)\)', demo.output)}
    assert set(pids) == {'walker_sim', 'cpg_node'}
    code = demo.stop(signal.SIGINT, timeout=3 * TIMEOUT)
    demo.check_clean_exit(code)
    for name in pids:
        assert f'{name} exited with 0' in demo.output, demo.output
    for pid in pids.values():  # reaped by the demo: nothing is left running
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    wait_until(lambda: odom.subscription.get_publisher_count() == 0, TIMEOUT,
               'walker_sim to leave the graph')


def test_cpg_demo_sigint_before_the_walk_exits_0(ros, launch_node):
    from rosgraph_msgs.msg import Clock
    clock = ros.recorder('/clock', Clock)
    demo = launch_node(executable=CPG_DEMO, label='cpg_demo_early')
    clock.wait_for(1, timeout=4 * TIMEOUT)  # walker_sim is up; the walk has not started
    demo.check_clean_exit(demo.stop(signal.SIGINT, timeout=3 * TIMEOUT))
    assert 'walker_sim exited with 0' in demo.output and 'cpg_node exited with 0' in \
        demo.output, demo.output

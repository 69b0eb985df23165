"""
SIGUSR1 prints every thread's stack and the node goes on; ``cpg_demo`` asks a held child first.

Real processes: ``cpg_node`` and ``walker_sim`` over DDS, and a child that ignores SIGINT for
the demo's escalation (its timeouts shortened, not its order).
"""

from pathlib import Path
import signal
import subprocess
import sys
import textwrap

from conftest import TIMEOUT, wait_until
from cpg_gait.ros import demo
from cpg_gait.ros.stacks import STACKS_SIGNAL
import pytest

pytestmark = pytest.mark.ros

WALKER_SIM = Path(sys.executable).parent / 'walker_sim'
#: What faulthandler writes for the thread that took the signal.
DUMP = 'most recent call first'


@pytest.mark.parametrize('executable', ['cpg_node', 'walker_sim'])
def test_a_node_prints_its_stacks_on_sigusr1_and_goes_on(ros, launch_node, executable):
    if executable == 'walker_sim':
        pytest.importorskip('mujoco')
        topic, node = '/clock', launch_node(executable=WALKER_SIM, label='walker_sim')
        from rosgraph_msgs.msg import Clock
        received = ros.recorder(topic, Clock)
    else:
        received = ros.recorder('/joint_references')
        node = launch_node(label='cpg_node')
    received.wait_for(1)
    node.popen.send_signal(STACKS_SIGNAL)
    # written a line at a time: wait for the main thread's frame, not the first header
    wait_until(lambda: DUMP in node.stderr and ' in main' in node.stderr, TIMEOUT,
               lambda: f'the stacks on stderr, the main thread in main(): {node.stderr}')
    assert 'File "' in node.stderr
    after = received.count()
    wait_until(lambda: received.count() > after + 10, TIMEOUT, 'messages after the dump')
    node.check_clean_exit(node.stop(signal.SIGINT))


def test_the_demo_asks_a_child_that_outlives_sigint_for_its_stacks_then_ends_it(
        tmp_path, monkeypatch, capsys):
    held = textwrap.dedent("""
        import signal, sys, time
        from cpg_gait.ros.stacks import print_stacks_on_signal
        print_stacks_on_signal()
        signal.signal(signal.SIGINT, lambda *_: None)   # held: SIGINT changes nothing
        print('ready', flush=True)
        while True:
            time.sleep(0.1)
    """)
    err = tmp_path / 'held.err'
    with open(tmp_path / 'held.out', 'w') as out, open(err, 'w') as stderr:
        child = subprocess.Popen([sys.executable, '-c', held], stdout=out, stderr=stderr)
    try:
        wait_until(lambda: 'ready' in (tmp_path / 'held.out').read_text(), TIMEOUT,
                   'the held child to start')
        monkeypatch.setattr(demo, 'STOP_TIMEOUT', 0.5)
        assert demo._stop({'held': child}) == {'held': -signal.SIGTERM}
    finally:
        child.kill()
        child.wait()
    warned = [line for line in capsys.readouterr().out.splitlines() if 'still running' in line]
    assert [line.rsplit(' ', 1)[1] for line in warned] == [STACKS_SIGNAL.name, 'SIGTERM']
    assert DUMP in err.read_text() and '<module>' in err.read_text(), err.read_text()

"""
The simulated clock of ``bench_sim_clock.py``: ``/clock`` at a fixed rate, paced on the wall.

::

    clock_publisher.py --rate 1000 --duration 12 [--activate /cpg_node]

Simulated time is the wall time since this process started (from 1 s, so that no reading is
zero), published every ``1 / rate`` s of it from a thread of its own. With ``--activate`` it
first takes the lifecycle node through configure and activate (a lifecycle node publishes
nothing before), while the clock runs. Prints ``active`` on stdout when the clock runs (and
the node is active), and the number of messages it sent at the end. Exit 0, or 3 when a
transition failed.
"""

import argparse
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.time import Time
from rosgraph_msgs.msg import Clock

#: Simulated time [ns] at the start: zero means "no time yet" to a node on /clock.
START_NS = 10**9


def main(argv=None):
    """Publish /clock until the duration has passed; return the exit status."""
    parser = argparse.ArgumentParser(prog='clock_publisher', description=__doc__.split('\n')[1])
    parser.add_argument('--rate', type=float, default=1000.0, help='/clock messages per s')
    parser.add_argument('--duration', type=float, default=12.0, help='wall time [s] to run')
    parser.add_argument('--activate', default=None,
                        help='a lifecycle node to configure and activate first')
    options = parser.parse_args(argv)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)  # SIGINT ends main
    node = Node('bench_clock')
    publisher = node.create_publisher(Clock, '/clock', 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    stop = threading.Event()
    sent = [0]
    start = time.monotonic_ns()
    period_ns = round(1e9 / options.rate)

    def run():
        tick = 0
        while not stop.is_set():
            tick += 1
            due = start + tick * period_ns
            delay = (due - time.monotonic_ns()) * 1e-9
            if delay > 0:
                time.sleep(delay)
            now = START_NS + time.monotonic_ns() - start
            publisher.publish(Clock(clock=Time(nanoseconds=now).to_msg()))
            sent[0] += 1
    clock = threading.Thread(target=run, daemon=True)
    clock.start()
    code = 0
    try:
        if options.activate and not _activate(node, options.activate):
            code = 3
        else:
            print('active', flush=True)
            time.sleep(max(0.0, options.duration - (time.monotonic_ns() - start) * 1e-9))
    except KeyboardInterrupt:  # stopped early: the count still goes out
        pass
    finally:
        stop.set()
        clock.join()
        print(f'sent {sent[0]}', flush=True)
        rclpy.try_shutdown()  # ends the spin
        spinner.join()
        node.destroy_node()
    return code


def _spin(executor):
    """Serve the node's callbacks until rclpy shuts down."""
    try:
        executor.spin()
    except ExternalShutdownException:
        pass


def _activate(node, name):
    """Configure and activate the lifecycle node ``name``; return whether both succeeded."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    client = node.create_client(ChangeState, f'{name}/change_state')
    if not client.wait_for_service(timeout_sec=30.0):
        return False
    for label in ('configure', 'activate'):
        future = client.call_async(ChangeState.Request(transition=Transition(label=label)))
        deadline = time.monotonic() + 30.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not future.done() or not future.result().success:
            return False
    return True


if __name__ == '__main__':
    sys.exit(main())

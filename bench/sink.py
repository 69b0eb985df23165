"""
A subscriber to the robot outputs of ``cpg_node`` for ``bench_robot.py``: count, write JSON.

::

    sink.py --output counts.json [--namespace /]

Subscribes to ``joint_commands`` (JointState), ``fwd/commands`` (Float64MultiArray) and
``jtc/joint_trajectory`` (JointTrajectory) so that the node's publishers have a matched
reader (as a controller would be) and really send; counts the messages until SIGINT, then
writes the counts. Exit status 0.
"""

import argparse
import json
import signal
import sys
import threading

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

TOPICS = (('joint_commands', JointState), ('fwd/commands', Float64MultiArray),
          ('jtc/joint_trajectory', JointTrajectory))


class Sink(Node):
    """One counting subscription per robot output."""

    def __init__(self):
        super().__init__('bench_sink')
        self.counts = {topic: 0 for topic, _ in TOPICS}
        self._subscriptions = [
            self.create_subscription(kind, topic, self._counter(topic), 10)
            for topic, kind in TOPICS]

    def _counter(self, topic):
        def count(_msg):
            self.counts[topic] += 1
        return count


def main(args=None):
    """Count until SIGINT; write the counts; return 0."""
    parser = argparse.ArgumentParser(prog='sink')
    parser.add_argument('--output', required=True)
    options = parser.parse_args(args)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor()
    node = Sink()
    executor.add_node(node)
    print('ready', flush=True)
    while not stop.is_set():
        executor.spin_once(timeout_sec=0.05)
    with open(options.output, 'w') as f:
        json.dump(node.counts, f)
    node.destroy_node()
    executor.shutdown()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

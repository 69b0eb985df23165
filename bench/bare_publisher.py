"""
The baseline of ``bench_node.py``: a bare rclpy node publishing a 3-joint JointState.

Its timer publishes on ``joint_references`` the same message as ``cpg_node`` (stamp, three
names, three positions, three velocities) and does nothing else: no pattern generator, no
parameters but ``publish_rate``, no subscription. Same command line as the node::

    bare_publisher.py [--executor single|events] --ros-args -p publish_rate:=1000.0

The timer is created after ``add_node`` and the events executor is polled with
``spin_once``, as ``cpg_node`` does (see the platform notes: ``EventsExecutor.spin()`` with
a timer created before ``add_node`` publishes nothing). Stops on SIGINT with status 0, also
when the signal lands while the executor builds its wait set or a callback publishes (the
``RCLError`` of a context shut down under the executor).
"""

import argparse
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState

TOPIC = 'joint_references'
JOINT_NAMES = ['knee_a', 'hip', 'knee_b']
POSITION = [-0.2, 0.8, 0.1]
VELOCITY = [0.3, -0.5, 0.2]


class BarePublisher(Node):
    """A timer publishing a constant JointState with the current stamp."""

    def __init__(self):
        super().__init__('bare_publisher')
        self.declare_parameter('publish_rate', 100.0)
        self._rate = float(self.get_parameter('publish_rate').value)
        self._publisher = self.create_publisher(JointState, TOPIC, 10)
        self._timer = None

    def start(self):
        """Create the timer (after the node was added to its executor)."""
        self._timer = self.create_timer(1.0 / self._rate, self._tick)

    def _tick(self):
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = JOINT_NAMES
        msg.position = POSITION
        msg.velocity = VELOCITY
        self._publisher.publish(msg)


def main(args=None):
    """Publish until SIGINT; return 0."""
    argv = list(sys.argv if args is None else args)
    parser = argparse.ArgumentParser(prog='bare_publisher')
    parser.add_argument('--executor', choices=('single', 'events'), default='single')
    options = parser.parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    try:
        if options.executor == 'events':
            from rclpy.experimental import EventsExecutor
            executor = EventsExecutor()
        else:
            executor = SingleThreadedExecutor()
        node = BarePublisher()
        executor.add_node(node)
        node.start()
        if options.executor == 'events':
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: B902
        # SIGINT shuts the context down under a spinning executor: building the next wait
        # set or publishing from a callback then raises RCLError. Not an error when stopping.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())

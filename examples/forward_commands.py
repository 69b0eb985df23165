"""
Read the node's forward commands as ``forward_command_controller`` does (pip-only install).

Start the node with a robot map and the topic::

    .venv/bin/cpg_node --ros-args -p robot_file:=walker_boom -p forward_commands_topic:=commands
    .venv/bin/python examples/forward_commands.py [--topic commands] [--count 5]

Each ``std_msgs/Float64MultiArray`` holds one position [rad] per joint of the map, in the
map's order (the order of the controller's ``joints`` parameter), every one within the map's
limits. The names come from ``joint_commands``, which the node publishes in the same tick.
"""

import argparse
import math

import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


def main():
    """Print ``--count`` commands, each joint by name in degrees."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--topic', default='commands')
    parser.add_argument('--names-topic', default='joint_commands',
                        help='the JointState that names the joints')
    parser.add_argument('--count', type=int, default=5, help='commands to print (0: all)')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('forward_commands_example')
    names = []
    printed = []

    def on_names(msg):
        names[:] = msg.name

    def on_command(msg):
        if not names or (args.count > 0 and len(printed) >= args.count):
            return
        joints = ', '.join(f'{n} {math.degrees(p):+.2f} deg' for n, p in zip(names, msg.data))
        print(f'{len(msg.data)} positions: {joints}', flush=True)
        printed.append(msg)

    node.create_subscription(JointState, args.names_topic, on_names, 10)
    node.create_subscription(Float64MultiArray, args.topic, on_command, 10)
    try:
        while rclpy.ok() and (args.count <= 0 or len(printed) < args.count):
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

"""
Print the joint references as they arrive, as ``ros2 topic echo`` does (pip-only install).

    .venv/bin/python examples/echo_references.py [--count 10] [--topic joint_references]
"""

import argparse

import rclpy
from sensor_msgs.msg import JointState


def main():
    """Print ``--count`` messages (0: until Ctrl-C), one line each."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--topic', default='joint_references')
    parser.add_argument('--count', type=int, default=10, help='messages to print (0: all)')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('echo_references')
    printed = []

    def show(msg):
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        joints = ', '.join(f'{n} {p:+.4f} rad {v:+.4f} rad/s'
                           for n, p, v in zip(msg.name, msg.position, msg.velocity))
        print(f'{stamp:.3f}: {joints}', flush=True)
        printed.append(stamp)

    node.create_subscription(JointState, args.topic, show, 10)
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

"""
Kick one joint of the pattern generator, as ``ros2 topic pub --once /perturbation`` does.

    .venv/bin/python examples/kick.py knee_b --velocity 0.35
    .venv/bin/python examples/kick.py hip --position 0.1 --topic /walker/perturbation

``--position`` [rad] is added to the joint's oscillator angle, ``--velocity`` [rad/s] to its
angular velocity. The node applies or refuses the message whole and says which in its log.
"""

import argparse
import time

import rclpy
from rclpy.duration import Duration
from sensor_msgs.msg import JointState


def main():
    """Wait for the node's subscription, publish one perturbation message, exit."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('joint', help='one of the node joint_names')
    parser.add_argument('--position', type=float, default=0.0, help='rad')
    parser.add_argument('--velocity', type=float, default=0.0, help='rad/s')
    parser.add_argument('--topic', default='perturbation')
    parser.add_argument('--timeout', type=float, default=10.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('kick')
    try:
        publisher = node.create_publisher(JointState, args.topic, 10)
        deadline = time.monotonic() + args.timeout
        while publisher.get_subscription_count() == 0:  # wait for discovery, as --once does
            if time.monotonic() > deadline:
                print(f'nobody subscribes to {publisher.topic_name}')
                return 1
            time.sleep(0.05)
        msg = JointState(name=[args.joint], position=[args.position],
                         velocity=[args.velocity])
        msg.header.stamp = node.get_clock().now().to_msg()
        publisher.publish(msg)
        # a reliable message is the subscriber's once it is acknowledged: wait for that,
        # not for a fixed time (0.2 s lost the kick on a loaded machine)
        if not publisher.wait_for_all_acked(Duration(nanoseconds=int(args.timeout * 1e9))):
            print(f'the kick was not acknowledged within {args.timeout:g} s')
            return 1
        print(f'kicked {args.joint}: {args.position:+g} rad, {args.velocity:+g} rad/s')
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())

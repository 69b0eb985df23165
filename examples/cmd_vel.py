"""
Walk at a speed for a while, then stop, as ``ros2 topic pub /cmd_vel`` would (pip-only install).

    .venv/bin/python examples/cmd_vel.py 0.5 [--duration 3] [--topic cmd_vel]

The node takes ``cmd_vel`` only with ``cmd_vel_enabled`` true (``examples/set_parameter.py
cmd_vel_enabled true``). ``linear.x`` [m/s] is the walking speed; the node stands when it is 0
or when no message came for ``cmd_vel_timeout`` (0.5 s), so a sender repeats it: this one
at ``--rate`` Hz for ``--duration`` s, then sends one 0 (the stop) and exits.
"""

import argparse
import time

from geometry_msgs.msg import Twist
import rclpy
from rclpy.duration import Duration


def main():
    """Publish the speed at a rate for a duration, then a stop; exit 1 without a subscriber."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('speed', type=float, help='walking speed [m/s]')
    parser.add_argument('--duration', type=float, default=3.0, help='seconds at that speed')
    parser.add_argument('--rate', type=float, default=10.0, help='messages per second')
    parser.add_argument('--topic', default='cmd_vel')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for the node to subscribe')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('cmd_vel_example')
    try:
        publisher = node.create_publisher(Twist, args.topic, 10)
        deadline = time.monotonic() + args.timeout
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                print(f'no subscriber on {args.topic} within {args.timeout:g} s')
                return 1
            rclpy.spin_once(node, timeout_sec=0.05)
        msg = Twist()
        msg.linear.x = args.speed
        end = time.monotonic() + args.duration
        sent = 0
        while time.monotonic() < end:
            publisher.publish(msg)
            sent += 1
            time.sleep(1.0 / args.rate)
        print(f'sent {sent} x {args.speed:g} m/s', flush=True)
        publisher.publish(Twist())  # linear.x = 0: stand
        print('sent 0 m/s: stop')
        # Reliable QoS: wait until the node has the stop before this process goes away.
        if not publisher.wait_for_all_acked(Duration(seconds=args.timeout)):
            print('the stop was not acknowledged')
            return 1
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())

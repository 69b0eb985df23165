"""
Report a foot touchdown to the node, as a robot's contact sensor would (pip-only install).

    .venv/bin/python examples/touchdown.py leg_b [--count 1] [--namespace /walker]

A foot's contact is ``std_msgs/Bool`` on ``touchdown/leg_a`` or ``touchdown/leg_b``, true
while the foot is loaded. A false -> true edge is a touchdown; with ``phase_reset_gain`` > 0
(``examples/set_parameter.py phase_reset_gain 1.0``) the node moves the gait's phase toward
where that foot lands: 0 for leg B, pi for leg A. This script sends ``--count`` edges (false,
then true), ``--interval`` s apart (edges closer than a quarter hip cycle are bounce and
ignored), waiting until the node has each one.
"""

import argparse
import time

import rclpy
from rclpy.duration import Duration
from std_msgs.msg import Bool


def main():
    """Send the edges; exit 1 when the node does not subscribe or acknowledge."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('leg', choices=('leg_a', 'leg_b'))
    parser.add_argument('--count', type=int, default=1, help='touchdowns to send')
    parser.add_argument('--interval', type=float, default=2.0, help='seconds between them')
    parser.add_argument('--namespace', default='', help="the node's namespace (/walker)")
    parser.add_argument('--timeout', type=float, default=10.0)
    args = parser.parse_args()
    topic = f'touchdown/{args.leg}'
    if args.namespace:
        topic = f'{args.namespace.rstrip("/")}/{topic}'
    rclpy.init()
    node = rclpy.create_node('touchdown_example')
    try:
        publisher = node.create_publisher(Bool, topic, 10)
        deadline = time.monotonic() + args.timeout
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                print(f'no subscriber on {topic} within {args.timeout:g} s')
                return 1
            rclpy.spin_once(node, timeout_sec=0.05)
        for i in range(args.count):
            if i:
                time.sleep(args.interval)
            publisher.publish(Bool(data=False))  # lifted
            publisher.publish(Bool(data=True))   # loaded: the edge is the touchdown
            if not publisher.wait_for_all_acked(Duration(seconds=args.timeout)):
                print(f'touchdown {i + 1} not acknowledged within {args.timeout:g} s')
                return 1
            print(f'touchdown {i + 1} of {args.leg} sent on {topic}', flush=True)
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())

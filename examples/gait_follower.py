"""
A controller's side: follow the joint references of ``cpg_node`` by joint name.

Run beside a node (``make run`` in another terminal)::

    .venv/bin/python examples/gait_follower.py [--duration 5] [--topic joint_references]

Each reference message gives, per joint name, the angle [rad] and angular velocity [rad/s] at
``header.stamp``; a joint controller tracks both, e.g. with a PD law
``torque = kp * (q_ref - q) + kd * (dq_ref - dq)``. This one only prints what it would track.
"""

import argparse
import time

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState


class GaitFollower(Node):
    """Keep the latest reference of every joint, looked up by name."""

    def __init__(self, topic):
        super().__init__('gait_follower')
        self.reference = {}
        self.count = 0
        self.create_subscription(JointState, topic, self.on_reference, 10)

    def on_reference(self, msg):
        """Store name -> (angle [rad], angular velocity [rad/s]) of one message."""
        self.reference = dict(zip(msg.name, zip(msg.position, msg.velocity)))
        self.count += 1


def main():
    """Follow the references for ``--duration`` seconds, then print the last ones."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--topic', default='joint_references')
    parser.add_argument('--duration', type=float, default=5.0, help='seconds to run')
    args = parser.parse_args()
    rclpy.init()
    node = GaitFollower(args.topic)
    end = time.monotonic() + args.duration
    try:
        while rclpy.ok() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    print(f'{node.count} references received')
    for name, (q_ref, dq_ref) in node.reference.items():
        print(f'{name}: {q_ref:+.4f} rad, {dq_ref:+.4f} rad/s')
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if node.count else 1


if __name__ == '__main__':
    raise SystemExit(main())

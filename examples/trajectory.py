"""
Read the node's trajectories as ``joint_trajectory_controller`` does (pip-only install).

Start the node with a robot map and the topic::

    .venv/bin/cpg_node --ros-args -p robot_file:=walker_boom -p trajectory_topic:=joint_trajectory
    .venv/bin/python examples/trajectory.py [--topic joint_trajectory] [--count 3]

Each ``trajectory_msgs/JointTrajectory`` is the gait's own future: ``trajectory_points``
points from ``header.stamp``, ``time_from_start`` evenly from 0 to ``trajectory_horizon``,
with positions [rad] and velocities [rad/s] in the map's joint order. The controller starts
it at the stamp and replaces the running one with each new message.
"""

import argparse
import math

import rclpy
from trajectory_msgs.msg import JointTrajectory


def main():
    """Print ``--count`` trajectories: names, points, horizon, first and last point."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--topic', default='joint_trajectory')
    parser.add_argument('--count', type=int, default=3, help='trajectories to print (0: all)')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('trajectory_example')
    printed = []

    def show(msg):
        if args.count > 0 and len(printed) >= args.count:
            return
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        last = msg.points[-1].time_from_start
        horizon = last.sec + last.nanosec * 1e-9
        print(f'{stamp:.3f}: {len(msg.points)} points over {horizon:g} s for '
              f'{", ".join(msg.joint_names)}', flush=True)
        for label, point in (('first', msg.points[0]), ('last', msg.points[-1])):
            joints = ', '.join(f'{math.degrees(p):+.2f} deg {math.degrees(v):+.1f} deg/s'
                               for p, v in zip(point.positions, point.velocities))
            print(f'  {label}: {joints}', flush=True)
        printed.append(stamp)

    node.create_subscription(JointTrajectory, args.topic, show, 10)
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

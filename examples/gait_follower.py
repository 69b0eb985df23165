"""
A controller's side: a PD law makes a simulated joint follow each reference of ``cpg_node``.

Run beside a node (``make run`` in another terminal)::

    .venv/bin/python examples/gait_follower.py [--duration 5 | --count 500]

Each reference message gives, per joint name, the angle [rad] and angular velocity [rad/s] at
``header.stamp``. Every joint here is a simulated one: a unit inertia [kg m^2] with viscous
friction, driven by the PD law ``torque = kp * (q_ref - q) + kd * (dq_ref - dq)``. Between two
messages the joint is integrated on the messages' own stamps (1 ms steps), against the last
reference carried forward by its velocity, as a real controller would see it. It starts at
rest at 0 rad; at the end it prints, per joint, the RMS and largest tracking error after the
first ``--settle`` seconds of stamps.
"""

import argparse
import math
import time

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState


class SimulatedJoint:
    """A unit inertia with friction, driven by a PD law toward a reference."""

    def __init__(self, kp, kd, friction):
        self.kp, self.kd, self.friction = kp, kd, friction
        self.q = 0.0
        self.dq = 0.0

    def step(self, q_ref, dq_ref, dt):
        """Apply the PD torque for ``dt`` seconds (semi-implicit Euler)."""
        torque = self.kp * (q_ref - self.q) + self.kd * (dq_ref - self.dq)
        self.dq += (torque - self.friction * self.dq) * dt
        self.q += self.dq * dt


class GaitFollower(Node):
    """Track every joint of the references by name with its own simulated joint."""

    def __init__(self, topic, kp, kd, friction, settle, step=1e-3):
        super().__init__('gait_follower')
        self.gains = (kp, kd, friction)
        self.settle = settle
        self.step = step
        self.joints = {}
        self.errors = {}
        self.last = None  # (stamp [s], {name: (q_ref, dq_ref)})
        self.start = None
        self.count = 0
        # deep enough to keep every reference while this process waits for the CPU: the
        # simulation runs on their stamps, and a lost one is a longer step
        self.create_subscription(JointState, topic, self.on_reference, 100)

    def on_reference(self, msg):
        """Integrate every joint up to this message's stamp, then compare it with the message."""
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        reference = dict(zip(msg.name, zip(msg.position, msg.velocity)))
        self.count += 1
        if self.last is None:
            self.start = stamp
        else:
            before, held = self.last
            span = stamp - before
            if span > 0.0:
                steps = max(1, math.ceil(span / self.step))
                dt = span / steps
                for name, (q_ref, dq_ref) in held.items():
                    joint = self.joints.setdefault(name, SimulatedJoint(*self.gains))
                    for k in range(steps):
                        joint.step(q_ref + dq_ref * k * dt, dq_ref, dt)
        for name, (q_ref, _) in reference.items():
            joint = self.joints.setdefault(name, SimulatedJoint(*self.gains))
            if stamp - self.start >= self.settle:
                self.errors.setdefault(name, []).append(q_ref - joint.q)
        self.last = (stamp, reference)

    def report(self):
        """Return one line per joint: RMS and largest tracking error, in rad and deg."""
        lines = []
        for name, errors in self.errors.items():
            rms = math.sqrt(sum(e * e for e in errors) / len(errors))
            worst = max(abs(e) for e in errors)
            lines.append(f'{name}: tracking error RMS {rms:.4f} rad ({math.degrees(rms):.2f} deg),'
                         f' max {worst:.4f} rad over {len(errors)} references')
        return lines


def main():
    """Follow ``--count`` references (or ``--duration`` seconds), then print the errors."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--topic', default='joint_references')
    parser.add_argument('--duration', type=float, default=5.0,
                        help='seconds to run (unless --count)')
    parser.add_argument('--count', type=int, default=0,
                        help='references to follow (0: --duration)')
    parser.add_argument('--kp', type=float, default=2500.0, help='stiffness [N m/rad]')
    parser.add_argument('--kd', type=float, default=100.0, help='damping [N m s/rad]')
    parser.add_argument('--friction', type=float, default=1.0, help='viscous friction [N m s/rad]')
    parser.add_argument('--settle', type=float, default=1.0,
                        help='seconds of stamps before the errors count')
    args = parser.parse_args()
    rclpy.init()
    node = GaitFollower(args.topic, args.kp, args.kd, args.friction, args.settle)
    end = time.monotonic() + args.duration

    def going():
        if args.count > 0:
            return node.count < args.count
        return time.monotonic() < end

    try:
        while rclpy.ok() and going():
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    print(f'{node.count} references received')
    lines = node.report()
    for line in lines:
        print(line)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if lines else 1


if __name__ == '__main__':
    raise SystemExit(main())

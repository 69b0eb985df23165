"""
Kick one joint of the pattern generator through its ``~/perturb`` service.

    .venv/bin/python examples/kick.py knee_b --velocity 0.35
    .venv/bin/python examples/kick.py hip --position 0.1 --node /walker/cpg_node

``--position`` [rad] is added to the joint's oscillator angle, ``--velocity`` [rad/s] to its
angular velocity. The node applies or refuses the kick whole and answers which: this prints
the answer and exits 0 when the kick was applied, 1 with the reason when it was refused (or
nobody answered). The request is the perturbation message's fields in a
``rcl_interfaces/srv/SetParametersAtomically`` form (``name``, ``position``, ``velocity``);
the ``perturbation`` topic takes the same kick without an answer.
"""

import argparse

from rcl_interfaces.srv import SetParametersAtomically
import rclpy
from rclpy.parameter import Parameter


def main():
    """Call ``<node>/perturb`` once with the kick; print the answer."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('joint', help='one of the node joint_names')
    parser.add_argument('--position', type=float, default=0.0, help='rad')
    parser.add_argument('--velocity', type=float, default=0.0, help='rad/s')
    parser.add_argument('--node', default='/cpg_node', help='fully qualified node name')
    parser.add_argument('--timeout', type=float, default=10.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('kick')
    try:
        service = f'{args.node}/perturb'
        client = node.create_client(SetParametersAtomically, service)
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(f'no service {service} within {args.timeout:g} s')
            return 1
        fields = {'name': [args.joint], 'position': [args.position],
                  'velocity': [args.velocity]}
        request = SetParametersAtomically.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in fields.items()])
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=args.timeout)
        if not future.done():
            print(f'no answer from {service} within {args.timeout:g} s')
            return 1
        result = future.result().result
        if not result.successful:
            print(f'kick refused: {result.reason}')
            return 1
        print(f'kicked {args.joint}: {args.position:+g} rad, {args.velocity:+g} rad/s '
              f'({result.reason})')
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())

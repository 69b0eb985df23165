"""
Set a parameter of a running node, as ``ros2 param set`` does (for a pip-only install).

    .venv/bin/python examples/set_parameter.py omega 2.0
    .venv/bin/python examples/set_parameter.py hip_amplitude 0.5236 --node /walker/cpg_node
    .venv/bin/python examples/set_parameter.py joint_names '[l_knee, hip, r_knee]'

The value is read as YAML, like ``ros2 param set``: write ``2.0`` for a double (``2`` is an
integer, which a double parameter refuses). Prints the node's answer; exit 1 if refused.
"""

import argparse

import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
import yaml


def main():
    """Send one SetParameters request and print the result."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('name')
    parser.add_argument('value', help='YAML: 2.0, true, [a, b, c], text')
    parser.add_argument('--node', default='/cpg_node', help='fully qualified node name')
    parser.add_argument('--timeout', type=float, default=10.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('set_parameter')
    try:
        client = AsyncParameterClient(node, args.node)
        if not client.wait_for_services(timeout_sec=args.timeout):
            print(f'no node {args.node} answered within {args.timeout:g} s')
            return 1
        value = yaml.safe_load(args.value)
        future = client.set_parameters([Parameter(args.name, value=value)])
        rclpy.spin_until_future_complete(node, future, timeout_sec=args.timeout)
        if not future.done():
            print('no answer')
            return 1
        (result,) = future.result().results
        if result.successful:
            print(f'set {args.name} = {value!r}')
            return 0
        print(f'refused: {result.reason}')
        return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())

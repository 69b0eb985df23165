"""
Start or stop the gait of a running node, as ``ros2 service call ~/walk`` does (pip-only).

    .venv/bin/python examples/walk.py true                 # walk (from the standing posture)
    .venv/bin/python examples/walk.py false --node /walker/cpg_node   # stand

Calls the node's ``~/walk`` (``std_srvs/srv/SetBool``); prints its answer, exit 1 when it
refuses or does not answer. An unanswered request is sent again every second: Fast DDS drops
the answer to a client the server has not matched yet, and a repeated walk changes nothing.
"""

import argparse
import time

import rclpy
from std_srvs.srv import SetBool

RESEND_S = 1.0  # s an answer is waited for before the request is sent again


def main():
    """Send a SetBool request to ``<node>/walk`` (again each second until answered); print it."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('walking', choices=('true', 'false'))
    parser.add_argument('--node', default='/cpg_node', help='fully qualified node name')
    parser.add_argument('--timeout', type=float, default=10.0)
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('walk')
    try:
        client = node.create_client(SetBool, f'{args.node}/walk')
        if not client.wait_for_service(timeout_sec=args.timeout):
            print(f'no service {args.node}/walk within {args.timeout:g} s')
            return 1
        deadline = time.monotonic() + args.timeout
        while True:
            future = client.call_async(SetBool.Request(data=args.walking == 'true'))
            rclpy.spin_until_future_complete(node, future, timeout_sec=RESEND_S)
            if future.done():
                break
            client.remove_pending_request(future)
            if time.monotonic() > deadline:
                print('no answer')
                return 1
        response = future.result()
        print(f'{"walking" if args.walking == "true" else "standing"}: '
              f'{"ok" if response.success else "refused"} ({response.message})')
        return 0 if response.success else 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    raise SystemExit(main())

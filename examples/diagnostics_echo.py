"""
Print the health of the running generators from ``/diagnostics`` (pip-only install).

    .venv/bin/python examples/diagnostics_echo.py [--count 3] [--node /cpg_node]

``cpg_node`` publishes one ``diagnostic_msgs/DiagnosticStatus`` a second, named after its
fully qualified name: level OK, WARN or ERROR, a message with every active reason, and its
values (achieved rate, gait, state, phase, counters). This prints each status as it comes,
``--count`` of them (0: until Ctrl-C), of every node or of ``--node`` only.
"""

import argparse

from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
import rclpy

LEVELS = {DiagnosticStatus.OK: 'OK', DiagnosticStatus.WARN: 'WARN',
          DiagnosticStatus.ERROR: 'ERROR', DiagnosticStatus.STALE: 'STALE'}


def level_name(level):
    """Return the word of a DiagnosticStatus level (one byte in Jazzy's Python messages)."""
    return LEVELS.get(bytes(level), repr(level))


def main():
    """Print ``--count`` statuses, one block each."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--count', type=int, default=3, help='statuses to print (0: all)')
    parser.add_argument('--node', default='', help='only this fully qualified node name')
    parser.add_argument('--topic', default='/diagnostics')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('diagnostics_echo')
    printed = []

    def show(msg):
        for status in msg.status:
            if args.node and status.name != args.node:
                continue
            if args.count > 0 and len(printed) >= args.count:
                return
            values = ', '.join(f'{v.key}={v.value}' for v in status.values)
            print(f'{status.name}: {level_name(status.level)} ({status.message})\n'
                  f'  {values}', flush=True)
            printed.append(status.name)

    node.create_subscription(DiagnosticArray, args.topic, show, 10)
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

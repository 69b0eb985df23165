"""
Flood a ``perturbation`` topic with JointState kicks as fast as one process can publish.

::

    flood_publisher.py --topic /ns/perturbation [--duration 5] [--at-least 0]
                       [--mode mixed|valid|invalid|oversized] [--rate 0] [--match-timeout 15]

Waits until a subscriber is matched (or exits 3 after ``--match-timeout`` s), prints one
line ``flooding START_MONOTONIC START_NS`` on stdout, publishes for ``--duration`` s in a
tight loop (or paced at ``--rate`` messages a second; 0, the default: as fast as it can) and
prints one JSON line with what it did (SIGUSR1 ends the flood early, with the same line: a
test ends it when it has seen what it waits for; either way it sends at least ``--at-least``
messages, however slowly a loaded machine lets it): ``sent``, ``valid``, ``invalid``,
``duration_s``, ``rate_hz`` and the window's bounds on the monotonic clock
(``start_monotonic``, ``end_monotonic``: the same clock as ``time.monotonic()`` in any other
process of the machine) and the system clock (``start_ns``, ``end_ns``: the clock of
``header.stamp``).

The valid kicks are tiny (velocity +1e-4 then -1e-4 rad/s on ``knee_a``: they cancel in
pairs); the invalid ones are each refused whole by ``cpg_node`` for a different reason (NaN,
infinity, 1e308, unknown or duplicate name, too many names, mismatched lengths). ``mixed``
alternates one valid and one invalid message. ``oversized`` sends one JointState of
OVERSIZED_NAMES names (800 044 bytes), serialized once and published as bytes, so that the
sender is not the bottleneck.
"""

import argparse
import itertools
import json
import math
import signal
import sys
import time

import rclpy
from sensor_msgs.msg import JointState

MODES = ('mixed', 'valid', 'invalid', 'oversized')
#: A paced flood sleeps until this long [s] before its next message, then busy-waits: a slow
#: flood must not take a core from the node it floods.
SLEEP_ABOVE_S = 0.002
#: Names of the ``oversized`` message (issue 8: 100 000 names cost the node its rate).
OVERSIZED_NAMES = 100_000


def joint_state(names, position=(), velocity=()):
    """Return a ``JointState`` with these names, positions [rad] and velocities [rad/s]."""
    msg = JointState()
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    return msg


VALID = [
    joint_state(['knee_a'], velocity=[1e-4]),
    joint_state(['knee_a'], velocity=[-1e-4]),
]

INVALID = [
    joint_state(['knee_a'], velocity=[math.nan]),
    joint_state(['hip'], position=[math.inf]),
    joint_state(['knee_b'], velocity=[1e308]),
    joint_state(['ankle'], velocity=[1e-4]),
    joint_state(['knee_a', 'knee_a'], velocity=[1e-4, 1e-4]),
    joint_state(['knee_a', 'hip', 'knee_b', 'extra'], velocity=[0.0] * 4),
    joint_state(['knee_a', 'knee_b'], position=[1e-4]),
    joint_state(['knee_b'], position=[-5e-324, 0.0], velocity=[-math.inf]),
]


def messages(mode):
    """Return the list of (message, valid) the flood cycles through."""
    if mode == 'valid':
        return [(m, True) for m in VALID]
    if mode == 'invalid':
        return [(m, False) for m in INVALID]
    if mode == 'oversized':
        from rclpy.serialization import serialize_message
        return [(serialize_message(joint_state(['x'] * OVERSIZED_NAMES)), False)]
    valid = itertools.cycle(VALID)
    return [item for bad in INVALID for item in ((next(valid), True), (bad, False))]


def main(args=None):
    """Flood the topic; return the exit status (0, or 3 when no subscriber appeared)."""
    parser = argparse.ArgumentParser(prog='flood_publisher')
    parser.add_argument('--topic', default='perturbation')
    parser.add_argument('--duration', type=float, default=5.0)
    parser.add_argument('--at-least', type=int, default=0)
    parser.add_argument('--mode', choices=MODES, default='mixed')
    parser.add_argument('--rate', type=float, default=0.0)
    parser.add_argument('--match-timeout', type=float, default=15.0)
    options = parser.parse_args(args)

    finish = []
    signal.signal(signal.SIGUSR1, lambda *_: finish.append(True))
    rclpy.init()
    node = rclpy.create_node('flood_publisher')
    try:
        publisher = node.create_publisher(JointState, options.topic, 10)
        deadline = time.monotonic() + options.match_timeout
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                print(f'no subscriber on {options.topic} within {options.match_timeout:g} s',
                      file=sys.stderr)
                return 3
            time.sleep(0.01)
        cycle = messages(options.mode)
        count = len(cycle)
        publish = publisher.publish
        sent = valid = 0
        start = time.monotonic()
        start_ns = time.time_ns()
        print(f'flooding {start!r} {start_ns}', flush=True)
        end = start + options.duration
        period = 1.0 / options.rate if options.rate > 0 else 0.0
        now = start
        while (now < end and not finish) or sent < options.at_least:
            if period and now < start + sent * period:  # paced: busy-wait, no sleep jitter
                if start + sent * period - now > SLEEP_ABOVE_S:  # but not for long
                    time.sleep(start + sent * period - now - SLEEP_ABOVE_S)
                now = time.monotonic()
                continue
            msg, ok = cycle[sent % count]
            publish(msg)
            sent += 1
            valid += ok
            now = time.monotonic()
        end_ns = time.time_ns()
        print(json.dumps({
            'topic': options.topic, 'mode': options.mode, 'sent': sent, 'valid': valid,
            'invalid': sent - valid, 'duration_s': now - start, 'rate_hz': sent / (now - start),
            'start_monotonic': start, 'end_monotonic': now, 'start_ns': start_ns,
            'end_ns': end_ns}), flush=True)
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())

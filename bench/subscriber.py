"""
The measuring end of ``bench_node.py``: count JointState messages over a window, write JSON.

::

    subscriber.py --output run.json [--duration 8] [--warmup 1] [--cpu-pid PID ...]
                  [--first-timeout 20] [--executor single|events] [--topic joint_references]

Prints ``ready`` on stdout once its subscription exists, waits for the first message (at
most ``--first-timeout`` s), lets ``--warmup`` s pass, then measures for ``--duration`` s.
Every message received is recorded (receive time and header stamp, both ns of the system
clock, so that stamp-to-receive is a latency); the window's bounds, for each ``--cpu-pid``
and itself the utime + stime clock ticks at both bounds (``/proc/PID/stat``), the machine's
busy and total ticks (``/proc/stat``) and the number of publishers on the topic go to the
JSON file too. The executor spins in a thread; the main thread only keeps the time. Exit
status 0, or 3 when no message came (the JSON says so).
"""

import argparse
import json
import os
import sys
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState


def cpu_ticks(pid):
    """Return utime + stime of process ``pid`` in clock ticks (None if it is gone)."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return int(fields[11]) + int(fields[12])  # fields 14 and 15 of proc(5)


class Recorder(Node):
    """A subscription appending (receive ns, stamp ns) for every message."""

    def __init__(self, topic):
        super().__init__('bench_subscriber')
        self.receive = []
        self.stamp = []
        self.first = threading.Event()
        self._subscription = self.create_subscription(JointState, topic, self._on_message, 10)

    def _on_message(self, msg):
        self.receive.append(time.time_ns())
        stamp = msg.header.stamp
        self.stamp.append(stamp.sec * 1_000_000_000 + stamp.nanosec)
        if not self.first.is_set():
            self.first.set()


def machine_ticks():
    """Return (busy, total) clock ticks of all CPUs from /proc/stat."""
    with open('/proc/stat') as f:
        values = [int(v) for v in f.readline().split()[1:]]
    idle = values[3] + (values[4] if len(values) > 4 else 0)  # idle + iowait
    total = sum(values[:8])  # without guest time, which user already counts
    return total - idle, total


def _sample(pids):
    ticks = {str(pid): cpu_ticks(pid) for pid in pids}
    ticks['machine'] = machine_ticks()
    return time.time_ns(), ticks


def main(args=None):
    """Record one window; return the exit status."""
    parser = argparse.ArgumentParser(prog='subscriber')
    parser.add_argument('--output', required=True)
    parser.add_argument('--duration', type=float, default=8.0)
    parser.add_argument('--warmup', type=float, default=1.0)
    parser.add_argument('--cpu-pid', type=int, action='append', default=[])
    parser.add_argument('--first-timeout', type=float, default=20.0)
    parser.add_argument('--executor', choices=('single', 'events'), default='single')
    parser.add_argument('--topic', default='joint_references')
    options = parser.parse_args(args)

    rclpy.init()
    started_ns = time.time_ns()
    if options.executor == 'events':
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    node = Recorder(options.topic)
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    print('ready', flush=True)
    result = {'started_ns': started_ns, 'executor': options.executor,
              'clk_tck': os.sysconf('SC_CLK_TCK'), 'self_pid': os.getpid()}
    pids = list(options.cpu_pid) + [os.getpid()]
    code = 0
    try:
        if not node.first.wait(options.first_timeout):
            result['error'] = f'no message within {options.first_timeout:g} s'
            code = 3
        else:
            time.sleep(options.warmup)
            result['window_start_ns'], result['cpu_start'] = _sample(pids)
            time.sleep(options.duration)
            result['window_end_ns'], result['cpu_end'] = _sample(pids)
            result['publishers'] = node.count_publishers(options.topic)
    except KeyboardInterrupt:
        result['error'] = 'interrupted'
        code = 130
    finally:
        stop.set()
        thread.join(2.0)
        count = len(node.receive)
        result['receive_ns'] = node.receive[:count]
        result['stamp_ns'] = node.stamp[:count]
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    with open(options.output, 'w') as f:
        json.dump(result, f)
    return code


if __name__ == '__main__':
    sys.exit(main())

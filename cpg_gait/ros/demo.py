"""
``cpg_demo``: the walker demo in one command, without ``launch`` (the pip-only path).

Starts ``walker_sim`` and ``cpg_node`` (robot map ``walker_boom``, the walking preset, on the
simulated clock, standing) as child processes with the same environment, waits until the
walker stands on the boom (``odom`` arrives and ``stand`` simulated seconds pass), starts the
walk with ``~/walk`` and prints the torso's progress. What ``launch/walker_demo.launch.py``
does on a full ROS install, but RViz and ``robot_state_publisher``.

Ctrl-C (SIGINT) or SIGTERM stops both children with SIGINT and exits 0 when both exited 0.
A child still running 20 s later prints its stacks (SIGUSR1, :mod:`cpg_gait.ros.stacks`), then
gets SIGTERM, and SIGKILL 20 s after that. A child that dies by itself stops the other and
the demo exits 1. Options: ``--mode`` hung|boom|free (default boom), ``--omega`` [rad/s]
(3.0), ``--hip-amplitude`` [rad] (0.6981), ``--real-time-factor`` (1.0), ``--stand`` [s of
simulated time] (1.0), ``--report-every`` [s of simulated time] (2.0).
"""

import argparse
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading

from cpg_gait.core.network import config_dir
from cpg_gait.ros.stacks import STACKS_SIGNAL
from nav_msgs.msg import Odometry
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import SetBool

NODE_NAME = 'cpg_demo'
STOP_TIMEOUT = 20.0  # s a child may take to exit on SIGINT before SIGTERM, then SIGKILL
STACKS_S = 1.0  # s given to a child that outlives its SIGINT to print its stacks
#: s of simulated time after which an unanswered ``~/walk true`` is sent again: Fast DDS drops
#: an answer to a client the server has not matched yet, and a repeated walk changes nothing.
WALK_RESEND_S = 1.0


def _executable(name):
    """Return the console script ``name`` next to this Python (the venv's), else on PATH."""
    candidate = Path(sys.executable).parent / name
    return str(candidate) if candidate.exists() else name


def _parse(argv):
    parser = argparse.ArgumentParser(prog='cpg_demo', description=__doc__.strip().splitlines()[0])
    parser.add_argument('--mode', default='boom', choices=('hung', 'boom', 'free'))
    parser.add_argument('--omega', type=float, default=3.0, help='hip frequency [rad/s]')
    parser.add_argument('--hip-amplitude', type=float, default=0.6981, help='A_h [rad]')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    parser.add_argument('--stand', type=float, default=1.0,
                        help='simulated seconds of standing before the walk')
    parser.add_argument('--report-every', type=float, default=2.0,
                        help='simulated seconds between progress lines')
    return parser.parse_args(argv)


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


class Demo(Node):
    """Watches ``odom``; starts the walk once the body has stood; prints the progress."""

    def __init__(self, stand, report_every):
        super().__init__(NODE_NAME)
        self._stand = stand
        self._report_every = report_every
        self._first = None
        self._walk_from = None
        self._last_report = -math.inf
        self._walk = self.create_client(SetBool, '/cpg_node/walk')
        self._request = None
        self._sent_at = -math.inf
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)

    def _on_odom(self, msg):
        t, x = _stamp(msg), msg.pose.pose.position.x
        if self._first is None:
            self._first = (t, x)
            self.get_logger().info(f'the walker stands at x = {x:.2f} m')
        unanswered = self._request is not None and not self._request.done()
        if t >= self._first[0] + self._stand and self._walk.service_is_ready() \
                and (self._request is None or (unanswered and t >= self._sent_at + WALK_RESEND_S)):
            if unanswered:
                self._walk.remove_pending_request(self._request)
            self._request = self._walk.call_async(SetBool.Request(data=True))
            self._request.add_done_callback(self._on_walk)
            self._sent_at = t
        if self._walk_from is not None and t >= self._last_report + self._report_every:
            self._last_report = t
            t0, x0 = self._walk_from
            self.get_logger().info(
                f't = {t:.1f} s: x = {x:.2f} m, {x - x0:+.2f} m in {t - t0:.1f} s of walking, '
                f'torso height {msg.pose.pose.position.z:.2f} m')
        if self._walk_from is None and self._request is not None and self._request.done():
            self._walk_from = (t, x)

    def _on_walk(self, future):
        response = future.result()
        if response is not None and response.success:
            self.get_logger().info('walking (~/walk true)')
        else:
            self.get_logger().error(f'~/walk refused: {getattr(response, "message", "")}')


class _Stop:
    received = []

    @classmethod
    def handler(cls, signum, frame):
        cls.received.append(signum)


def _start(args):
    env = dict(os.environ)  # whole: the wheel bootstrap needs LD_LIBRARY_PATH
    walker = ['--ros-args', '-p', f'mode:={args.mode}',
              '-p', f'real_time_factor:={float(args.real_time_factor)!r}']
    cpg = ['--ros-args', '-p', 'robot_file:=walker_boom',
           '-p', f'network_file:={config_dir() / "hip_knee_walk.yaml"}',
           '-p', 'use_sim_time:=true', '-p', f'omega:={float(args.omega)!r}',
           '-p', f'hip_amplitude:={float(args.hip_amplitude)!r}',
           '-p', 'publish_rate:=1000.0', '-p', 'start_walking:=false']
    children = {}
    for name, extra in (('walker_sim', walker), ('cpg_node', cpg)):
        # own process groups: a terminal's Ctrl-C reaches the demo only, which stops them
        children[name] = subprocess.Popen([_executable(name)] + extra, env=env,
                                          process_group=0)
        print(f'[INFO] [{NODE_NAME}]: started {name} (pid {children[name].pid})', flush=True)
    return children


def _stop(children):
    """SIGINT every running child and wait; return {name: exit code}."""
    for child in children.values():
        if child.poll() is None:
            child.send_signal(signal.SIGINT)
    codes = {}
    for name, child in children.items():
        codes[name] = _wait(child, STOP_TIMEOUT)
        # one that outlives its SIGINT first prints where it is held (cpg_gait.ros.stacks)
        for sig, timeout in ((STACKS_SIGNAL, STACKS_S), (signal.SIGTERM, STOP_TIMEOUT),
                             (signal.SIGKILL, STOP_TIMEOUT)):
            if codes[name] is not None:
                break
            print(f'[WARN] [{NODE_NAME}]: {name} still running: {sig.name}', flush=True)
            child.send_signal(sig)
            codes[name] = _wait(child, timeout)
        print(f'[INFO] [{NODE_NAME}]: {name} exited with {codes[name]}', flush=True)
    return codes


def _wait(child, timeout):
    """Return the exit code of ``child`` within ``timeout`` [s], or None."""
    try:
        return child.wait(timeout)
    except subprocess.TimeoutExpired:
        return None


def main(args=None):
    """Run the demo until SIGINT/SIGTERM or a child's exit; return the exit status."""
    argv = list(sys.argv[1:] if args is None else args)
    options = _parse(argv)
    _Stop.received.clear()
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _Stop.handler)
    children = _start(options)
    code = 0
    node = None
    try:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        node = Demo(options.stand, options.report_every)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not _Stop.received:
            executor.spin_once(timeout_sec=0.1)
            ended = [n for n, c in children.items() if c.poll() is not None]
            if ended:
                print(f'[ERROR] [{NODE_NAME}]: {", ".join(ended)} exited by itself '
                      f'({children[ended[0]].returncode}): stopping', flush=True)
                code = 1
                break
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        codes = _stop(children)
    if any(c != 0 for c in codes.values()):
        code = 1
    return code


if __name__ == '__main__':
    sys.exit(main())

"""
The free walker over DDS, real processes with no other parameter than the issue's.

``walker_sim -p mode:=free`` beside ``cpg_node -p robot_file:=walker -p use_sim_time:=true``:
both nodes start (in either order, ``--order``), the bench listens to ``odom`` and stops them
with SIGINT after ``--duration`` seconds of simulated time or at a fall (the torso below half
its standing height or pitched beyond 60°, as ``cpg_sim walk`` counts one). It prints and
writes (``bench/free_dds_results.json``, ``--output``) the distance, the fall, the speed over
the second half, both exit codes, when the node's ticks came (``joint_commands``' stamps)
and the CPU time each process used, beside the wall time from the first start to the stop.
The in-process figures of the same settings come from ``cpg_sim walk --mode free --link dds``
(``bench_free.py``), and with the ticks late as here from ``--link dds~S``
(``bench_tick_jitter.py``).

Run from the repository root with the venv: ``.venv/bin/python bench/bench_free_dds.py``.
"""

import argparse
import json
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

OUT = Path(__file__).resolve().parent / 'free_dds_results.json'
BIN = Path(sys.executable).parent
FALL_PITCH = math.radians(60.0)


def _environment(domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_LOG_DIR', str(Path.cwd() / 'log' / 'ros'))
    return env


def _start(env, order, rtf):
    walker = [str(BIN / 'walker_sim'), '--ros-args', '-p', 'mode:=free',
              '-p', f'real_time_factor:={rtf}']
    node = [str(BIN / 'cpg_node'), '--ros-args', '-p', 'robot_file:=walker',
            '-p', 'use_sim_time:=true']
    commands = [walker, node] if order == 'walker-first' else [node, walker]
    procs = []
    for command in commands:
        procs.append(subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE, text=True))
        time.sleep(1.0)
    return procs


def _stop(procs):
    codes = []
    for p in procs:
        p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            codes.append(p.wait(timeout=30))
        except subprocess.TimeoutExpired:
            p.kill()
            codes.append('killed')
    return codes


class _Odometry:
    """The torso's samples from ``odom``: simulated time, x, z, pitch."""

    def __init__(self, node):
        from nav_msgs.msg import Odometry
        self.samples = []
        node.create_subscription(Odometry, 'odom', self._take, 50)

    def _take(self, msg):
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        o = msg.pose.pose.orientation
        pitch = 2.0 * math.atan2(o.y, o.w)
        self.samples.append((t, msg.pose.pose.position.x, msg.pose.pose.position.z, pitch))


class _Ticks:
    """The stamps of ``joint_commands`` [ns of simulated time]: when cpg_node's ticks came."""

    def __init__(self, node):
        from sensor_msgs.msg import JointState
        self.stamps = []
        node.create_subscription(JointState, 'joint_commands', self._take, 50)

    def _take(self, msg):
        self.stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    def figures(self, period_ms=10):
        """
        Return how late the ticks came and how far apart, from the second second on.

        How late: the counts of ticks 0, 1, … 9 ms after their due time; how far apart: the
        smallest, median and largest interval [ms]. A tick is due every ``period_ms`` of
        simulated time (cpg_node's timer on /clock), at the residue most ticks have (on
        time); walker_sim's clock moves in whole ms. A timer whose phase slips by a ms within
        the run shows its later ticks as 9 ms late.
        """
        ms = sorted({round(s / 1e6) for s in self.stamps})
        ms = [m for m in ms if m - ms[0] >= 1000] if ms else []
        if len(ms) < 2:
            return None
        residues = [0] * period_ms
        for m in ms:
            residues[m % period_ms] += 1
        due = residues.index(max(residues))
        late = residues[due:] + residues[:due]
        gaps = sorted(b - a for a, b in zip(ms, ms[1:]))
        return {'ticks': len(ms), 'lateness_ms_counts': late,
                'interval_ms_min_median_max': [gaps[0], gaps[len(gaps) // 2], gaps[-1]]}


def _cpu_seconds(proc):
    """Return the CPU time [s] a running process has used (user + system), or None."""
    try:
        fields = Path(f'/proc/{proc.pid}/stat').read_text().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def run(duration, order, rtf, domain, wall_limit):
    """Run the loop once; return its figures."""
    import rclpy
    env = _environment(domain)
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rclpy.init()
    node = rclpy.create_node('bench_free_dds')
    odom = _Odometry(node)
    ticks = _Ticks(node)
    procs = _start(env, order, rtf)
    fell_at, start = None, time.monotonic()
    try:
        while time.monotonic() - start < wall_limit:
            rclpy.spin_once(node, timeout_sec=0.1)
            s = odom.samples
            if len(s) < 2:
                continue
            standing = max(z for _, _, z, _ in s[:20])
            t, _, z, pitch = s[-1]
            if fell_at is None and (z < 0.5 * standing or abs(pitch) > FALL_PITCH):
                fell_at = t
            if fell_at is not None or t - s[0][0] >= duration:
                break
    finally:
        wall = time.monotonic() - start
        cpu = {Path(p.args[0]).name: _cpu_seconds(p) for p in procs}
        codes = _stop(procs)
        errors = [p.stderr.read()[-2000:] for p in procs]
        node.destroy_node()
        rclpy.try_shutdown()
    s = odom.samples
    if not s:
        return {'error': 'no odom received', 'exit_codes': codes, 'stderr': errors}
    t0, x0 = s[0][0], s[0][1]
    half = next(i for i, sample in enumerate(s) if sample[0] >= 0.5 * (t0 + s[-1][0]))
    span = s[-1][0] - s[half][0]
    return {'order': order, 'real_time_factor': rtf, 'simulated_s': round(s[-1][0] - t0, 2),
            'distance_m': round(s[-1][1] - x0, 2), 'fell': fell_at is not None,
            'fall_time_s': None if fell_at is None else round(fell_at - t0, 2),
            'speed_mps': round((s[-1][1] - s[half][1]) / span, 3) if span > 0 else None,
            'exit_codes': codes, 'ticks': ticks.figures(),
            'cpu_s': {name: None if c is None else round(c, 2) for name, c in cpu.items()},
            'wall_s': round(wall, 2)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--duration', type=float, default=60.0, help='simulated seconds')
    parser.add_argument('--order', action='append', default=[],
                        choices=('walker-first', 'node-first'), help='start order (repeat)')
    parser.add_argument('--rtf', type=float, default=1.0, help="walker_sim's real-time factor")
    parser.add_argument('--domain', type=int, default=1 + os.getpid() % 200)
    parser.add_argument('--output', default=str(OUT))
    args = parser.parse_args(argv)
    runs = []
    for order in args.order or ['walker-first', 'node-first']:
        result = run(args.duration, order, args.rtf, args.domain,
                     wall_limit=3.0 * args.duration / args.rtf + 30.0)
        print(json.dumps(result), flush=True)
        runs.append(result)
    Path(args.output).write_text(json.dumps({'date': time.strftime('%Y-%m-%d'),
                                             'runs': runs}, indent=1) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())

"""
CPU cost of the robot outputs of ``cpg_node`` at 1 kHz against the node without them.

Three configurations of ``cpg_node`` at ``publish_rate`` 1000 Hz, each executor: ``plain``
(``joint_references`` only), ``commands`` (``robot_file:=walker_boom``: ``joint_commands`` too)
and ``robot`` (all outputs: also ``forward_commands_topic`` and ``trajectory_topic`` with
10-point, 0.1 s look-aheads at 50 Hz); the target is on ``robot`` against ``plain``.
Each run has ``subscriber.py`` on ``joint_references`` (rate, intervals, and the node's CPU:
utime + stime of ``/proc/PID/stat`` over the window, % of one core) and ``sink.py`` on the
three robot topics (so that they have a reader, as a controller would be), both in other
processes. The configurations alternate, ``--rounds`` times (3; 1 with ``--quick``), and the
medians are compared, as CPU share and as CPU per tick (share / achieved rate; a starved
run on a loaded machine has fewer ticks). Target: robot / plain CPU per tick <= 1.3 (same
executor).

Then in process: the cost of one tick's robot outputs (map, saturation check, JointState and
Float64MultiArray) and of one trajectory (look-ahead of the core and 10 mapped points); and
the process CPU of one reliable write to a reader in another process, by thread — the part
of each extra output that is the middleware's, not the node's — beside the floor of any such
write here: one bare UDP datagram that wakes a waiting process.
"""

import argparse
import json
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

import bench_node
import benchlib

RATE = 1000.0
TARGET_CPU_RATIO = 1.3
CONFIGS = {
    'plain': [],
    'commands': ['-p', 'robot_file:=walker_boom'],  # joint_commands only: the share of one output
    'robot': ['-p', 'robot_file:=walker_boom', '-p', 'forward_commands_topic:=fwd/commands',
              '-p', 'trajectory_topic:=jtc/joint_trajectory'],
}
SINK = benchlib.BENCH_DIR / 'sink.py'
CLOCK_TICK = os.sysconf('SC_CLK_TCK')  # /proc's CPU times are in these


def run(config, executor, domain, tmp, warmup, duration):
    """Run one node configuration with its subscribers; return the figures."""
    env = bench_node.ros_env(domain)
    tag = f'{config}-{executor}-{domain}'
    out, counts = Path(tmp) / f'{tag}.json', Path(tmp) / f'{tag}.counts.json'
    command = [str(Path(sys.executable).parent / 'cpg_node'), '--executor', executor,
               '--ros-args', '-p', f'publish_rate:={RATE:.1f}', *CONFIGS[config]]
    loadavg = os.getloadavg()[0]
    node = bench_node.Process(command, env, Path(tmp) / f'{tag}.node.log')
    sink = bench_node.Process([sys.executable, str(SINK), '--output', str(counts)], env,
                              Path(tmp) / f'{tag}.sink.log')
    sub = None
    try:
        sub = bench_node.start_subscriber(env, out, warmup, duration, node.pid,
                                          Path(tmp) / f'{tag}.sub.log')
        sub_code = bench_node.wait_window(sub, warmup, duration)
    finally:
        if sub is not None:
            sub.stop()
        sink_code = sink.stop()
        node_code = node.stop()
    result = {'config': config, 'executor': executor, 'domain': domain,
              'loadavg_1min': round(loadavg, 2), 'node_exit': node_code,
              'sink_exit': sink_code, 'subscriber_exit': sub_code}
    record = bench_node.read_window(out, sub_code)
    if 'error' in record:
        result['error'] = record['error']
        result['node_log'] = node.tail()
        return result
    result.update(bench_node.analyse(record, RATE, node.pid))
    try:
        result['sink_counts'] = json.loads(counts.read_text())
    except (OSError, ValueError):
        result['sink_counts'] = None
    return result


def in_process(domain, quick):
    """Return µs per call of one tick's robot outputs and of one trajectory, in process."""
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    import rclpy
    from rclpy.parameter import Parameter
    from cpg_gait.ros.node import CpgNode
    number = 2000 if quick else 20000
    rclpy.init()
    try:
        overrides = [Parameter('robot_file', value='walker_boom'),
                     Parameter('forward_commands_topic', value='fwd/commands'),
                     Parameter('trajectory_topic', value='jtc/joint_trajectory')]
        node = CpgNode(parameter_overrides=overrides)
        try:
            outputs, gen = node._robot, node._gen
            gen.advance_to(1.0)
            theta, dtheta = gen.state_in('rad')
            stamp = divmod(node.get_clock().now().nanoseconds, 1_000_000_000)
            outputs._trajectory, trajectory = None, outputs._trajectory  # the tick part only
            tick = benchlib.per_call_us(
                lambda: outputs.publish(stamp, 0, theta, dtheta), number, 5)
            outputs._trajectory = trajectory
            look = benchlib.per_call_us(lambda: outputs._publish_trajectory(stamp),
                                        max(number // 20, 100), 5)
            predict = benchlib.per_call_us(lambda: gen.predict(outputs._offsets, unit='rad'),
                                           max(number // 20, 100), 5)
            mapped = benchlib.per_call_us(lambda: outputs.robot.map_checked(theta, dtheta),
                                          number, 5)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return {'tick_outputs_us': tick[0], 'trajectory_us': look[0], 'predict_us': predict[0],
            'map_checked_us': mapped[0],
            'per_second_at_1khz_us': tick[0] * RATE + look[0] * 50.0}


def _thread_cpu():
    """Return {thread kind: utime + stime [s]} of this process's threads."""
    out = {}
    for stat in Path('/proc/self/task').glob('*/stat'):
        try:
            text = stat.read_text()
        except OSError:  # the thread ended
            continue
        name = text[text.index('(') + 1:text.rindex(')')]
        fields = text[text.rindex(')') + 2:].split()
        key = ('caller' if int(stat.parent.name) == os.getpid()
               else 'dds.ev' if name.startswith('dds.ev') else 'other')
        out[key] = out.get(key, 0.0) + (int(fields[11]) + int(fields[12])) / CLOCK_TICK
    return out


def _cost_per_call(action, number, cpu):
    """
    Return {key: CPU [µs] per call of ``action``}, called every 1 ms against the loop idle.

    ``cpu()`` returns {key: CPU time [s]}; two idle and two calling rounds of ``number``
    iterations alternate, and the means of each kind are subtracted.
    """
    rounds = {True: [], False: []}
    for call in (False, True, False, True):
        before = cpu()
        for _ in range(number):
            if call:
                action()
            time.sleep(0.001)
        after = cpu()
        rounds[call].append({k: (after[k] - before.get(k, 0.0)) / number * 1e6 for k in after})

    def mean(call, key):
        return statistics.mean(r.get(key, 0.0) for r in rounds[call])
    keys = {k for r in rounds[True] + rounds[False] for k in r}
    return {key: mean(True, key) - mean(False, key) for key in keys}


def dds_write_cost(domain, quick, tmp):
    """
    Return the process CPU [µs] of one reliable JointState write to a reader in another process.

    Writes the serialized bytes (as the node does) every 1 ms to ``sink.py``, and sleeps the
    same way without writing; the difference per write, split by thread: the calling thread,
    Fast DDS's event thread (``dds.ev``) and the rest.
    """
    env = bench_node.ros_env(domain)
    os.environ.update(env)
    import rclpy
    from rclpy.node import Node
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    sink = bench_node.Process([sys.executable, str(SINK), '--output', str(Path(tmp) / 'w.json')],
                              env, Path(tmp) / 'write.sink.log')
    number = 1000 if quick else 5000
    rclpy.init()
    try:
        node = Node('bench_dds_write')
        publisher = node.create_publisher(JointState, 'joint_commands', 10)
        deadline = time.monotonic() + 20.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        data = serialize_message(JointState(name=[f'j{k}' for k in range(6)],
                                            position=[0.1] * 6, velocity=[0.2] * 6))
        written = _cost_per_call(lambda: publisher.publish(data), number, _thread_cpu)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        sink.stop()
    cost = {key: written.get(key, 0.0) for key in ('caller', 'dds.ev', 'other')}
    cost['total'] = sum(cost.values())
    return {f'{k}_us': round(v, 1) for k, v in cost.items()}


def wakeup_floor(quick):
    """
    Return the caller's CPU [µs] of one UDP datagram to a process blocked waiting for it.

    The least any write to a reader in another process can cost the writer on this machine
    (a system call that wakes another process), measured as :func:`dds_write_cost` is: a
    send every 1 ms against the same loop without the send.
    """
    import socket
    reader = subprocess.Popen(
        [sys.executable, '-c', 'import socket\n'
         's = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n'
         's.bind(("127.0.0.1", 0)); print(s.getsockname()[1], flush=True)\n'
         'while True: s.recv(2048)'], stdout=subprocess.PIPE, text=True)
    try:
        port = int(reader.stdout.readline())
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        data, address = bytes(200), ('127.0.0.1', port)
        sent = _cost_per_call(lambda: sender.sendto(data, address), 1000 if quick else 5000,
                              lambda: {'caller': time.thread_time()})
        sender.close()
    finally:
        reader.kill()
        reader.wait()
    return round(sent['caller'], 1)


def main(argv=None):
    """Run the benchmark, print it and merge it into the results."""
    parser = argparse.ArgumentParser(prog='bench_robot', description=__doc__.split('\n')[1])
    benchlib.add_common_options(parser)
    parser.add_argument('--rounds', type=int, default=None)
    parser.add_argument('--domain', type=int, default=None)
    parser.add_argument('--executor', action='append', choices=bench_node.EXECUTORS,
                        help='run only this executor (repeatable; default both)')
    options = parser.parse_args(argv)
    started = time.time()
    domains = bench_node.Domains(options.domain if options.domain is not None
                                 else 40 + os.getpid() % 80)
    warmup, duration = (0.5, 3.0) if options.quick else (1.0, 8.0)
    rounds = options.rounds or (1 if options.quick else 3)
    runs = []
    executors = options.executor or bench_node.EXECUTORS
    with tempfile.TemporaryDirectory(prefix='cpg_bench_robot_') as tmp:
        for executor in executors:
            for _ in range(rounds):
                for config in CONFIGS:
                    r = run(config, executor, domains.take(), tmp, warmup, duration)
                    runs.append(r)
                    if 'error' in r:
                        print(f'  {executor:6s} {config:5s} ERROR {r["error"]}\n'
                              f'{r.get("node_log", "")}', flush=True)
                    else:
                        print(f'  {executor:6s} {config:5s} {r["rate_hz"]:7.1f} Hz'
                              f'  CPU {r["cpu_share"] * 100:5.1f} %'
                              f'  p99 {r["interval_ms"]["p99"]:5.2f} ms'
                              f'  sink {r["sink_counts"]}'
                              f'  (load average {r["loadavg_1min"]:.2f})', flush=True)
    parts = in_process(domains.take(), options.quick)
    with tempfile.TemporaryDirectory(prefix='cpg_bench_write_') as tmp:
        parts['dds_write'] = dds_write_cost(domains.take(), options.quick, tmp)
    parts['wakeup_floor_us'] = wakeup_floor(options.quick)
    rows, verdicts = [], {}
    for executor in executors:
        cpu = {c: [r['cpu_share'] for r in runs if r['executor'] == executor
                   and r['config'] == c and 'error' not in r] for c in CONFIGS}
        rate = {c: [r['rate_hz'] for r in runs if r['executor'] == executor
                    and r['config'] == c and 'error' not in r] for c in CONFIGS}
        tick = {c: [r['cpu_us_per_message'] for r in runs if r['executor'] == executor
                    and r['config'] == c and 'error' not in r] for c in CONFIGS}
        share = {c: statistics.median(tick[c]) for c in CONFIGS if tick[c]}
        if not cpu['plain'] or not cpu['robot']:
            rows.append([executor, 'n/a', 'n/a', 'n/a', '', '', 'MISS'])
            verdicts[executor] = {'verdict': 'MISS', 'reason': 'a run failed'}
            continue
        plain, robot = statistics.median(cpu['plain']), statistics.median(cpu['robot'])
        tick_plain, tick_robot = statistics.median(tick['plain']), statistics.median(tick['robot'])
        ratio, tick_ratio = robot / plain, tick_robot / tick_plain
        # the verdict on the cost of a tick: on a loaded machine a starved run achieves
        # fewer ticks, which lowers its CPU share but not the cost of each tick
        ok = tick_ratio <= TARGET_CPU_RATIO
        verdicts[executor] = {'cpu_plain': plain, 'cpu_robot': robot, 'ratio': ratio,
                              'us_per_tick_plain': tick_plain, 'us_per_tick_robot': tick_robot,
                              'tick_ratio': tick_ratio, 'us_per_tick': share,
                              'verdict': benchlib.verdict(ok)}
        rows.append([executor,
                     f'{plain * 100:.1f} % ({", ".join(f"{v * 100:.1f}" for v in cpu["plain"])})',
                     f'{robot * 100:.1f} % ({", ".join(f"{v * 100:.1f}" for v in cpu["robot"])})',
                     f'{statistics.median(rate["plain"]):.1f} / '
                     f'{statistics.median(rate["robot"]):.1f} Hz',
                     f'{tick_plain:.0f} / {share.get("commands", math.nan):.0f} / '
                     f'{tick_robot:.0f} µs',
                     f'{ratio:.2f}x / {tick_ratio:.2f}x',
                     benchlib.verdict(ok)])
    table = {'title': f'cpg_node at {RATE:g} Hz: CPU with all robot outputs against without '
                      f'(median of {rounds} alternating runs), target <= {TARGET_CPU_RATIO:g}x '
                      'per tick',
             'columns': ['executor', 'CPU plain (runs)', 'CPU robot outputs (runs)',
                         'rate plain / robot', 'CPU per tick plain / commands / all',
                         'ratio share / per tick', 'verdict'],
             'rows': rows}
    part_table = {'title': 'Robot outputs in process (best of 5 rounds)',
                  'columns': ['part', 'cost'],
                  'rows': [['one tick: map + joint_commands + forward commands',
                            f"{parts['tick_outputs_us']:.1f} µs"],
                           ['  of which RobotMap.map_checked',
                            f"{parts['map_checked_us']:.1f} µs"],
                           ['one trajectory: look-ahead + 10 points + publish',
                            f"{parts['trajectory_us']:.0f} µs"],
                           ['  of which PatternGenerator.predict (0.1 s)',
                            f"{parts['predict_us']:.0f} µs"],
                           ['per second at 1 kHz with trajectories at 50 Hz',
                            f"{parts['per_second_at_1khz_us'] / 1e4:.1f} % of a core"],
                           ['one reliable JointState write to another process (process CPU)',
                            f"{parts['dds_write']['total_us']:.0f} µs"],
                           ['  of which the calling thread / Fast DDS event thread / other',
                            f"{parts['dds_write']['caller_us']:.0f} / "
                            f"{parts['dds_write']['dds.ev_us']:.0f} / "
                            f"{parts['dds_write']['other_us']:.0f} µs"],
                           ['one bare UDP datagram to a waiting process (the floor of any '
                            'write)', f"{parts['wakeup_floor_us']:.0f} µs"]]}
    for t in (table, part_table):
        benchlib.print_table(t)
    summary = [[f'robot outputs at {RATE:g} Hz, {row[0]} executor: CPU vs without',
                f'{row[5]} ({row[1].split(" (")[0]} -> {row[2].split(" (")[0]}, '
                f'{row[4]} a tick plain / joint_commands only / all)',
                f'<= {TARGET_CPU_RATIO:g}x per tick', row[6]]
               for row in rows]
    loads = [r['loadavg_1min'] for r in runs]
    notes = ['CPU is utime + stime of the node process over the window, % of one core; '
             'sink.py reads the three robot topics in another process',
             f'1-minute load average at the start of the runs: {min(loads):.2f} to '
             f'{max(loads):.2f} (other sessions share this {os.cpu_count()}-CPU machine)']
    benchlib.update_results('robot', {
        'summary': summary, 'title': 'Robot outputs of cpg_node (bench_robot.py)',
        'window_s': duration, 'warmup_s': warmup, 'rounds': rounds, 'runs': runs,
        'in_process': parts, 'verdicts_1khz': verdicts,
        'targets': {'cpu_ratio': TARGET_CPU_RATIO}, 'tables': [table, part_table],
        'notes': notes,
    }, options, started)
    return 0


if __name__ == '__main__':
    sys.exit(main())

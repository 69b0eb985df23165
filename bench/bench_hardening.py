"""
Achieved rates of ``cpg_node`` under issue 22's starving inputs (items 3 and 14), and costs.

Runs ``cpg_node`` at 100 Hz, each with ``subscriber.py`` on ``joint_references`` in another
process, in these configurations:

* ``plain``: nothing else;
* ``vanishing clients``: during the window, five times over, a process sends 20
  ``get_parameters`` requests and exits without reading the answers (10-12 Hz before);
* ``robot, no trajectories`` and ``robot, 1000-point look-aheads``: ``robot_file:=walker_boom``,
  then with 1000-point trajectories over 0.1 s at 20 Hz (warned of at start-up; the
  look-ahead runs in its own thread).

Then in process: the CPU of one look-ahead (integration, blend, map) for a grid of
``trajectory_points`` x ``trajectory_horizon``, beside :func:`look_ahead_cost`'s estimate.
Prints the figures and writes them to ``bench/hardening_results.json``.
"""

import argparse
import json
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import bench_node

OUTPUT = Path(__file__).resolve().parent / 'hardening_results.json'
RATE = 100.0
HOSTILE_CLIENT = """
import rclpy
from rcl_interfaces.srv import GetParameters
rclpy.init()
node = rclpy.create_node('hostile_client')
client = node.create_client(GetParameters, '/cpg_node/get_parameters')
assert client.wait_for_service(15.0)
for _ in range(20):
    client.call_async(GetParameters.Request(names=['omega']))
node.destroy_node()
rclpy.shutdown()
"""
ROBOT = ['-p', 'robot_file:=walker_boom']  # walker is the free walker, with its feedback
LOOK_AHEAD = ROBOT + ['-p', 'trajectory_topic:=joint_trajectory', '-p',
                      'trajectory_points:=1000', '-p', 'trajectory_horizon:=0.1', '-p',
                      'trajectory_rate:=20.0']
CONFIGS = {'plain': [], 'vanishing clients': [], 'robot, no trajectories': ROBOT,
           'robot, 1000-point look-aheads': LOOK_AHEAD}


def run(config, domain, tmp, warmup, duration):
    """Run one configuration; return the subscriber's figures."""
    env = bench_node.ros_env(domain)
    tag = f'{config.replace(" ", "_").replace(",", "")}-{domain}'
    out = Path(tmp) / f'{tag}.json'
    command = [str(Path(sys.executable).parent / 'cpg_node'), '--ros-args', '-p',
               f'publish_rate:={RATE:.1f}', *CONFIGS[config]]
    node = bench_node.Process(command, env, Path(tmp) / f'{tag}.node.log')
    sub = bench_node.Process(
        [sys.executable, str(bench_node.SUBSCRIBER), '--output', str(out), '--duration',
         str(duration), '--warmup', str(warmup), '--cpu-pid', str(node.pid),
         '--first-timeout', '20'], env, Path(tmp) / f'{tag}.sub.log')
    hostile = None
    if config == 'vanishing clients':
        def clients():
            time.sleep(warmup + 2.0)  # after the first message and the warm-up, roughly
            for _ in range(5):
                subprocess.run([sys.executable, '-c', HOSTILE_CLIENT], env=env, timeout=60,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        hostile = threading.Thread(target=clients, daemon=True)
        hostile.start()
    try:
        sub.popen.wait(20 + warmup + duration + 20)
    finally:
        sub.stop()
        if hostile is not None:
            hostile.join(60)
        node.stop()
    if not out.exists():
        return {'error': 'no subscriber output', 'node_log': node.tail()}
    record = json.loads(out.read_text())
    figures = bench_node.analyse(record, RATE, node.pid)
    log = Path(node.log_path).read_text()
    figures['answers_dropped_lines'] = log.count('went away before its answer')
    figures['failed_to_send_lines'] = log.count('failed to send response')
    return figures


def look_ahead_costs():
    """Return [(points, horizon, measured ms, estimated ms)] of one look-ahead."""
    from cpg_gait.core.network import load_network
    from cpg_gait.core.pattern_generator import PatternGenerator
    from cpg_gait.robot.robot_map import load_robot_map
    from cpg_gait.robot.skill import GaitSkill
    from cpg_gait.ros.look_ahead import look_ahead_cost
    network = load_network(None)
    gen = PatternGenerator(network, omega=4.0, hip_amplitude=0.3, unit='rad',
                           start='limit-cycle')
    robot = load_robot_map('walker_boom', network.names)
    skill = GaitSkill(gen)
    rows = []
    for points, horizon in ((10, 0.1), (10, 2.0), (100, 0.5), (1000, 0.1), (1000, 2.0)):
        offsets = [k * horizon / (points - 1) for k in range(points)]
        times = []
        for _ in range(5):
            start = time.process_time()
            theta, dtheta = gen.predict(offsets, unit='rad')
            theta, dtheta = skill.blend_future(theta, dtheta, gen.t, offsets, 'rad')
            for th, dth in zip(theta.tolist(), dtheta.tolist()):
                skill.planned_references(robot, th, dth)
            times.append(time.process_time() - start)
        rows.append((points, horizon, statistics.median(times) * 1e3,
                     look_ahead_cost(points, horizon) * 1e3))
    return rows


def main(argv=None):
    """Run the configurations and the cost grid; print and write the figures."""
    parser = argparse.ArgumentParser(prog='bench_hardening', description=__doc__.split('\n')[1])
    parser.add_argument('--duration', type=float, default=10.0)
    parser.add_argument('--warmup', type=float, default=1.0)
    parser.add_argument('--domain', type=int, default=150)
    options = parser.parse_args(argv)
    results = {'date': time.strftime('%Y-%m-%d %H:%M'), 'target_hz': RATE, 'runs': {}}
    with tempfile.TemporaryDirectory() as tmp:
        for k, config in enumerate(CONFIGS):
            figures = run(config, options.domain + k, tmp, options.warmup, options.duration)
            results['runs'][config] = figures
            if 'error' in figures:
                print(f'{config:32s} {figures["error"]}: {figures["node_log"]}', flush=True)
                continue
            print(f'{config:32s} {figures["rate_hz"]:7.1f} Hz, stamp interval max '
                  f'{figures["stamp_interval_ms"]["max"]:.1f} ms, skipped ticks '
                  f'{figures["skipped_ticks"]}, node CPU {100 * figures["cpu_share"]:.0f} %, '
                  f'dropped-answer lines {figures["answers_dropped_lines"]}', flush=True)
    results['look_ahead_ms'] = [
        {'points': p, 'horizon_s': h, 'measured_ms': round(m, 3), 'estimated_ms': round(e, 3)}
        for p, h, m, e in look_ahead_costs()]
    for row in results['look_ahead_ms']:
        print(f'look-ahead {row["points"]:5d} points over {row["horizon_s"]:g} s: '
              f'{row["measured_ms"]:.2f} ms (estimated {row["estimated_ms"]:.2f} ms)')
    OUTPUT.write_text(json.dumps(results, indent=1) + '\n')
    print(f'written to {OUTPUT}')


if __name__ == '__main__':
    main()

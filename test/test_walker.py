"""The physical client on real MuJoCo: the hung walker tracks, the boom walker walks."""

from dataclasses import replace
import math
import subprocess
import sys

from cpg_gait.core.network import config_dir, ConfigError, load_network
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.walker.body import load_controller, model_path, run_walk, WalkerSim
import numpy as np
import pytest

pytest.importorskip('mujoco')


@pytest.fixture(scope='module')
def parts():
    return (load_network(config_dir() / 'hip_knee_walk.yaml'), load_robot_map('walker_boom'),
            load_controller())


def test_the_model_is_the_installed_dm_control_walker():
    path = model_path()
    assert path.name == 'walker.xml' and path.parent.name == 'suite'
    assert 'site-packages' in str(path) or 'dist-packages' in str(path)


def test_cpg_node_does_not_import_mujoco():
    code = ('import sys, cpg_gait.ros.node, cpg_gait.core.pattern_generator, '
            'cpg_gait.robot.robot_map; '
            'bad = [m for m in sys.modules if m.split(".")[0] in ("mujoco", "dm_control")]; '
            'sys.exit(1 if bad else 0)')
    assert subprocess.run([sys.executable, '-c', code], timeout=60).returncode == 0


def test_torques_never_exceed_the_actuator_limits(parts):
    _, robot, controller = parts
    sim = WalkerSim(robot, controller, 'boom')
    sim.reset(np.zeros(6))
    np.testing.assert_allclose(sim.torque_limit, [100, 50, 20, 100, 50, 20])
    tau = sim.torques(np.full(6, 2.0), np.full(6, 50.0))  # far from the state: saturates
    np.testing.assert_allclose(np.abs(tau), sim.torque_limit)
    assert sim.last_saturated.all()


def test_hung_walker_tracks_the_references(parts):
    network, robot, controller = parts
    result = run_walk(network, robot, controller, 'hung', omega=4.0, hip_amplitude_deg=50.0,
                      duration=3.0, record=False)
    assert not result.fell
    assert abs(result.distance_m) < 1e-3  # the torso stays where it hangs
    for name, rms in result.tracking_rms_deg.items():
        assert rms < 2.0, name


def test_boom_walker_walks_forward_without_falling(parts):
    network, robot, controller = parts
    result = run_walk(network, robot, controller, 'boom', omega=3.0, hip_amplitude_deg=40.0,
                      duration=6.0, record=True)
    assert not result.fell and result.fall_time_s is None
    assert result.distance_m > 0.5 * result.predicted_speed_mps * 6.0
    assert result.speed_mps > 0.5 * result.predicted_speed_mps
    assert result.swing_scuff_fraction < 0.2
    assert result.swing_clear_span >= 0.8  # every swing >= 1 cm up over its centred 80 %
    assert result.swing_count >= 2  # both feet, in the last 3 s (a cycle is 2.1 s)
    assert result.swing_clear_fraction > 0.8
    assert set(result.summary()) == set(result.KEYS)
    # both feet take turns carrying the body
    loaded = result.record['loaded']
    assert loaded[:, 0].any() and loaded[:, 1].any() and not loaded.all(axis=1).all()


def test_the_papers_swing_foot_comes_lower_than_the_walking_presets(parts):
    # the measure can fail: Table 2's knee sets bring the swing foot below 1 cm mid-swing
    _, robot, controller = parts
    result = run_walk(load_network(), robot, controller, 'boom', omega=3.0,
                      hip_amplitude_deg=40.0, duration=6.0, record=False)
    assert result.swing_clear_fraction > 0.0
    assert result.swing_clear_span < 0.5


def test_a_hung_walker_measures_no_swings(parts):
    network, robot, controller = parts
    result = run_walk(network, robot, controller, 'hung', omega=4.0, hip_amplitude_deg=30.0,
                      duration=1.0, record=False)
    assert result.swing_count == 0
    assert result.swing_clear_span is None and result.swing_clear_fraction is None


def test_foot_heights_are_their_lowest_points_above_the_floor(parts):
    _, robot, controller = parts
    for mode, height in (('hung', controller.hung_height), ('boom', 0.0)):
        sim = WalkerSim(robot, controller, mode)
        sim.reset(np.zeros(6))  # straight legs, level feet: the soles at the height
        for side in ('right', 'left'):
            assert sim.foot_lowest(side) - sim._floor_z == pytest.approx(height, abs=2e-4)


def test_a_pitched_over_torso_counts_as_a_fall(parts):
    network, robot, controller = parts
    result = run_walk(network, robot, controller, 'free', omega=3.0, hip_amplitude_deg=40.0,
                      duration=4.0, pushes=[(0.2, -800.0, 0.3)], record=False)
    assert result.fell and 0.2 < result.fall_time_s <= 4.0


def test_bad_mode_and_controller_files_are_refused(parts, tmp_path):
    _, robot, controller = parts
    with pytest.raises(ConfigError, match='mode'):
        WalkerSim(robot, controller, 'flying')
    bad = tmp_path / 'c.yaml'
    bad.write_text('gains: {hip: {kp: 1, kd: 1}}\n')
    with pytest.raises(ConfigError, match='knee'):
        load_controller(bad)
    bad.write_text((config_dir() / 'walker_controller.yaml').read_text().replace(
        'kp: 600.0', 'kp: .nan'))
    with pytest.raises(ConfigError, match='kp'):
        load_controller(bad)


def test_a_gentler_start_ramps_to_the_gait(parts):
    network, robot, controller = parts
    result = run_walk(network, robot, controller, 'hung', omega=3.0, hip_amplitude_deg=50.0,
                      duration=8.0, start_gait=(3.0, 30.0))
    right_hip = robot.joint_names.index('right_hip')
    hip = np.degrees(result.record['q_ref'][:, right_hip] - robot.offset[right_hip])
    t = result.record['t']
    assert np.abs(hip[t < 2.0]).max() == pytest.approx(15.0, abs=1.0)  # A_h / 2 at the start
    assert np.abs(hip[t > 6.5]).max() == pytest.approx(25.0, abs=1.0)  # and at the end


def test_predicted_speed_is_step_length_times_omega_over_pi(parts):
    from cpg_gait.walker.body import predicted_speed
    network, robot, _ = parts
    speed = predicted_speed(network, robot, 3.0, 50.0)
    knees_straightish = 2 * 0.95 * math.sin(math.radians(25.0)) * 3.0 / math.pi
    assert speed == pytest.approx(knees_straightish, rel=0.02)


def test_stance_feedforward_holds_the_weight_at_the_ankle(parts):
    _, robot, controller = parts
    assert controller.stance_feedforward
    sim = WalkerSim(robot, controller, 'boom')
    pose = np.radians([30.0, 0.0, -30.0, -10.0, -90.0, 45.0])  # right leg ahead, left folded
    sim.reset(pose)
    for _ in range(10):  # the body settles onto the front foot
        sim.step(pose, np.zeros(6))
    assert sim.loaded('leg_b') and not sim.loaded('leg_a')
    tau = sim.stance_torques()
    hip = sim.data.xanchor[sim.model.joint('right_hip').id]
    ankle = sim.data.xanchor[sim.model.joint('right_ankle').id]
    # the body behind the front foot: the hip pulls it forward with the weight x the lever
    # arm, less what holds the leg's own weight up
    lever = ankle[0] - hip[0]
    assert lever > 0.4
    own = sim.data.qfrc_bias[sim.model.joint('right_hip').dofadr[0]]
    assert 0.0 < own < 0.3 * sim.weight * lever
    assert tau[0] == pytest.approx(own - sim.weight * lever, rel=0.02)
    assert tau[2] == 0.0 and not tau[3:].any()  # no ankle term, nothing on the lifted leg


def test_slip_is_the_sole_sliding_not_the_foot_moving(parts):
    _, robot, controller = parts
    sim = WalkerSim(robot, controller, 'boom')
    pose = np.zeros(6)
    sim.reset(pose)
    for _ in range(20):  # the body settles onto both feet
        sim.step(pose, np.zeros(6))
    assert sim.forces['right'] > 0.0
    assert sim.slip_speed('right') < 0.01
    sim.data.qvel[sim.model.joint('rootx').dofadr[0]] = 0.5  # the whole body slides forward
    sim.step(pose, np.zeros(6))  # 1 ms of friction slows the sole a little
    assert 0.8 * 0.5 < sim.slip_speed('right') <= 0.5


def test_a_foot_rolling_over_its_toe_does_not_slip(parts):
    # at ω 4, A_h 50° the stance foot rolls from heel to toe: its centre moves, its sole not
    network, robot, controller = parts
    result = run_walk(network, robot, controller, 'boom', omega=4.0, hip_amplitude_deg=50.0,
                      duration=3.0, record=False)
    assert result.stance_slip_mps < 0.05
    assert result.stance_slip_mps < 0.5 * result.stance_foot_speed_mps


# -- free, on the feedback ---------------------------------------------------------------------

def free_walk(duration, **kwargs):
    from cpg_gait.walker.body import run_walk_with_map
    robot = load_robot_map('walker')
    return run_walk_with_map(load_network(robot.parameters['network_file']), robot,
                             load_controller(mode='free'), 'free', duration,
                             stand_first=0.5, **kwargs)


def test_the_free_walker_walks_from_standing_on_its_feedback():
    """Seconds of simulated time: the shipped map's gait and feedback, no other setting."""
    result = free_walk(8.0, record=True)
    assert not result.fell
    assert result.distance_m > 1.5   # 17-23 m in 60 s (bench/bench_free.py, README)
    assert result.phase_resets > 5   # its touchdowns end its swings
    torso = np.asarray(result.record['torso'])
    assert torso[:, 1].min() > 1.0   # upright throughout
    assert_commands_within_velocity_limits(result)


def assert_commands_within_velocity_limits(result):
    """
    No joint's command moves faster than the map's velocity limit, 10 ms apart.

    Not even where the legs swap roles: the hips moved at up to 49 rad/s there without the
    hand-over, and the ankles, which follow the thighs, at 11.8 rad/s with it, before the
    slew guard (cpg_gait/robot/slew.py).
    """
    t, q_ref = np.asarray(result.record['t']), np.asarray(result.record['q_ref'])
    rate = np.abs(np.diff(q_ref, axis=0)) / np.diff(t)[:, None]
    robot = load_robot_map('walker')
    fastest = dict(zip(robot.joint_names, rate.max(axis=0)))
    assert all(fastest[n] <= v * (1 + 1e-9) for n, v in
               zip(robot.joint_names, robot.velocity_limit)), fastest


def test_the_free_walker_walks_over_the_dds_link():
    """In process as over DDS: references at 100 Hz, states at 200 Hz, 2 ms late each way."""
    from cpg_gait.walker.body import parse_link
    result = free_walk(8.0, link=parse_link('dds:2'), record=True)
    assert not result.fell
    assert result.distance_m > 1.5
    assert_commands_within_velocity_limits(result)


def test_the_free_walker_holds_a_commanded_speed_by_its_foot_placement():
    """
    ``speed`` as cmd_vel: the map keeps its gait and the placement's integral holds the speed.

    30 s of simulated time over the DDS link, the speed over the second half (measured: within
    1 %; over 60 s: bench/bench_free.py); the hold settles over many steps (at 20 s, 0.25 m/s
    was still 0.32).
    """
    from cpg_gait.walker.body import parse_link
    slow, fast = (free_walk(30.0, speed=v, link=parse_link('dds:2')) for v in (0.25, 0.4))
    assert not slow.fell and not fast.fell
    assert slow.speed_mps == pytest.approx(0.25, rel=0.15)
    assert fast.speed_mps == pytest.approx(0.4, rel=0.15)
    assert fast.speed_mps - slow.speed_mps > 0.08
    # the gait stayed: the kinematic prediction is the map's own gait's
    assert slow.predicted_speed_mps == pytest.approx(fast.predicted_speed_mps)


def test_a_tumbling_free_walker_is_a_fall_not_a_refused_sample():
    """
    A torso turned over (the root hinge past ±π) is a fall, and the walk ends with its result.

    The feedback takes the pitch as an IMU gives it, and a sample it refuses is dropped as the
    node drops it. It raised FeedbackRefused('pitch 3.14339 is beyond ±3.14159').
    """
    result = free_walk(4.0, pushes=[(1.0, 800.0, 0.3)], record=True)
    assert result.fell and 1.0 < result.fall_time_s < 2.0
    assert np.abs(result.record['torso'][:, 2]).max() > math.pi   # it did turn over


def test_the_free_walker_falls_without_its_feedback():
    """The same gait open loop: the feedback is what keeps it up (a test that can fail)."""
    from cpg_gait.robot.feedback import FeedbackGains
    result = free_walk(8.0, feedback=FeedbackGains())
    assert result.fell or result.distance_m < 0.5


def test_the_ideal_link_is_the_lockstep_walk():
    """``link=IDEAL`` is the default; a DDS link changes what the body gets (it can fail)."""
    from cpg_gait.walker.body import DDS, IDEAL
    ideal = free_walk(2.0, record=True)
    same = free_walk(2.0, record=True, link=IDEAL)
    dds = free_walk(2.0, record=True, link=DDS)
    assert np.array_equal(ideal.record['q'], same.record['q'])
    assert not np.array_equal(ideal.record['q_ref'], dds.record['q_ref'])


def test_a_dds_link_sends_references_at_its_period_and_late():
    """The generator's side sends its references on its ticks only (every 10 ms here)."""
    from cpg_gait.walker.body import Link
    seen = []
    free_walk(0.2, link=Link(0.01, 0.005, 0.003),
              observer=lambda k, t, sim, q, dq: seen.append((k, tuple(q))))
    ticks = [k for (k, q), (_, before) in zip(seen[1:], seen[:-1]) if q != before]
    assert len(ticks) >= 15 and all(k % 10 == 0 for k in ticks)   # the node's ticks only


def test_a_jittered_dds_link_ticks_late_as_over_dds_and_never_out_of_turn():
    """Each tick is late by whole ms drawn from the measured lateness, before the next one."""
    from cpg_gait.walker.body import DDS_TICK_LATENESS, parse_link
    runs = []
    for text in ('dds~1', 'dds~1', 'dds~2'):
        seen = []
        free_walk(1.5, link=parse_link(text),
                  observer=lambda k, t, sim, q, dq: seen.append((k, tuple(q))))
        runs.append([k for (k, q), (_, before) in zip(seen[1:], seen[:-1]) if q != before])
    sent = runs[0]
    assert runs[1] == sent and runs[2] != sent   # the seed's draw, the same each time
    late = [k % 10 for k in sent]
    assert len(sent) >= 90 and max(late) < len(DDS_TICK_LATENESS)
    assert late.count(0) > len(late) / 3 and any(late)   # mostly on time, not always
    assert [k // 10 for k in sent] == sorted({k // 10 for k in sent})   # one per period


def test_command_hold_gives_the_acceleration_between_commands_until_they_stop():
    from cpg_gait.walker.body import CommandHold
    hold = CommandHold([0.0], [0.0])
    assert hold.acceleration(0.0).tolist() == [0.0]   # none before a second command
    hold.receive([0.1], [1.0], 0.01, 1.0)
    assert hold.acceleration(1.005) == pytest.approx([100.0])
    assert hold.acceleration(1.019) == pytest.approx([100.0])
    assert hold.acceleration(1.021).tolist() == [0.0]   # two intervals late: the sender stopped
    hold.receive([0.1], [2.0], 0.0, 1.03)   # no interval (unstamped): no acceleration
    assert hold.acceleration(1.03).tolist() == [0.0]


@pytest.mark.parametrize('text', ['udp', 'ideal:1', 'dds:x', 'dds:-1', 'dds:101', 'dds:1.5',
                                  'ideal~1', 'dds~', 'dds~x', 'dds:2~-1', 'dds:', 'ideal:',
                                  'dds:~3', 'dds: 3', 'dds~1_000', 'dds~+2'])
def test_bad_links_are_refused(text):
    from cpg_gait.walker.body import parse_link
    with pytest.raises(ConfigError, match='link|latency|seed'):
        parse_link(text)


def test_links_parse():
    from cpg_gait.walker.body import DDS, IDEAL, parse_link
    assert parse_link('ideal') == IDEAL and parse_link('dds') == DDS
    assert parse_link('dds:3').latency == pytest.approx(0.003)
    assert parse_link('dds:3').command_period == DDS.command_period
    assert parse_link('dds~7') == replace(DDS, jitter=7)
    assert parse_link('dds:3~7') == replace(parse_link('dds:3'), jitter=7)
    assert DDS.jitter is None

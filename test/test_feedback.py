"""
The sensory feedback's laws (cpg_gait.robot.feedback), each against what its text says.

A real pattern generator and the walker's robot map; the samples are what the walker's
sensors (or its topics) give: joint angles, the torso's pitch and rate, the forward speed.
"""

import math
import random

from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.core.phase_reset import PhaseReset
from cpg_gait.robot.feedback import ENGAGE_S, entrainment_excess, FeedbackGains
from cpg_gait.robot.feedback import FeedbackRefused
from cpg_gait.robot.feedback import HANDOVER_S, hold_target, measured_phase, OTHER
from cpg_gait.robot.feedback import PRE_LATCH, SensoryFeedback, smoothstep, SWING_START
from cpg_gait.robot.feedback import SPEED_HOLD_FADE, SPEED_HOLD_LIMIT, SPEED_HOLD_STEP
from cpg_gait.robot.feedback import stance_offset, swing_progress
from cpg_gait.robot.inputs import SPECS
from cpg_gait.robot.robot_map import load_robot_map
from cpg_gait.robot.skill import GaitSkill
import pytest

ROBOT = load_robot_map('walker_boom')
NAMES = list(ROBOT.joint_names)
NET = load_network()


def generator(omega=4.0, phase=0.0):
    gen = PatternGenerator(NET, omega=omega, dt=1e-3)
    gen.reset('limit-cycle', phase=phase)
    return gen


def joints(feedback, t, positions=None, velocities=None):
    positions = positions or [0.0] * len(NAMES)
    feedback.joints(t, NAMES, positions, velocities or [0.0] * len(NAMES))


def test_the_gains_are_the_node_parameters_with_their_defaults():
    gains = FeedbackGains()
    assert not gains.active
    for field in ('entrainment', 'hold', 'gravity', 'placement_offset', 'placement_speed',
                  'speed_integral', 'liftoff_blend', 'placement_fade', 'earliest_touchdown',
                  'timeout'):
        assert getattr(gains, field) == SPECS[f'feedback_{field}'].default
    chosen = FeedbackGains.from_parameters({'feedback_hold': 0.2, 'feedback_gravity': 1.0,
                                            'omega': 3.0})
    assert (chosen.hold, chosen.gravity, chosen.entrainment) == (0.2, 1.0, 0.0)
    assert chosen.active


def test_swing_progress_runs_from_lift_off_to_touchdown_for_each_leg():
    lag = 0.3
    assert swing_progress(lag, 'leg_a', lag) == pytest.approx(0.0)
    assert swing_progress(lag + math.pi, 'leg_a', lag) == pytest.approx(math.pi)
    assert swing_progress(lag + math.pi, 'leg_b', lag) == pytest.approx(0.0)
    assert swing_progress(lag + 0.5 * math.pi, 'leg_b', lag) < 0.0   # before its swing


def test_the_gate_closes_smoothly_over_its_width_and_holds_at_the_end():
    width = 0.4
    assert hold_target(math.pi - width - 0.01, width) == 1.0
    values = [hold_target(math.pi - width * (1 - k / 10), width) for k in range(11)]
    assert values == sorted(values, reverse=True)
    assert values[-1] == 0.0 and hold_target(math.pi + 0.2, width) == 0.0


def test_a_held_swing_waits_for_its_touchdown_then_walks_on():
    gen = generator(omega=4.0)
    fb = SensoryFeedback(ROBOT, FeedbackGains(hold=0.3))
    skill = GaitSkill(gen, phase_reset=PhaseReset(0.0, touchdown_lag=ROBOT.touchdown_lag),
                      feedback=fb)
    fb.start(gen.phase)
    t = 0.0
    while t < 1.5:   # two swings' worth at ω 4, no foot lands
        t += 1e-3
        skill.contact('leg_b', True, t)
        skill.contact('leg_a', False, t)
        skill.advance_to(t)
    held = gen.phase
    assert fb.swing == 'leg_a' and fb.gate < 1e-3
    assert swing_progress(held, 'leg_a', fb.lag) == pytest.approx(math.pi, abs=0.05)
    for _ in range(200):   # leg A lands: the roles swap, the gate opens, the phase runs
        t += 1e-3
        skill.contact('leg_b', True, t)
        skill.contact('leg_a', True, t)
        skill.advance_to(t)
    assert fb.swing == 'leg_b' and fb.gate == 1.0
    assert gen.phase - held > 0.3


def test_the_rate_laws_do_not_depend_on_how_the_ticks_cut_the_time():
    # A simulated clock over DDS ticks the node every 2 to 28 ms (10 ms on average). Taken
    # once per tick, the gate closed up to a tick late in the swing's phase, and the walk
    # depended on the ticks' lengths.
    rng = random.Random(3)
    ticks = {'even': [1e-3] * 1500,
             'irregular': [rng.choice((2, 5, 9, 10, 10, 11, 14, 28)) * 1e-3
                           for _ in range(150)]}
    runs = {}
    for name, lengths in ticks.items():
        gen = generator(omega=4.0, phase=1.0)
        fb = SensoryFeedback(ROBOT, FeedbackGains(hold=0.3, entrainment=1.0))
        skill = GaitSkill(gen, feedback=fb)
        fb.start(gen.phase)
        positions, velocities = [0.0] * len(NAMES), [0.0] * len(NAMES)
        (jb, cb), (ja, ca) = fb._hips['leg_b'], fb._hips['leg_a']
        positions[jb], positions[ja] = cb * 0.2, ca * 0.2  # a body ahead of the network
        joints(fb, 0.0, positions, velocities)
        t, phases = 0.0, []
        for length in lengths:
            t = round(t + length, 6)
            if t > 1.2:
                break
            skill.contact('leg_b', True, t)
            skill.contact('leg_a', False, t)
            joints(fb, t, positions, velocities)
            skill.advance_to(t)
            phases.append((t, gen.phase, fb.gate))
        runs[name] = {round(t * 1000): (phase, gate) for t, phase, gate in phases}
    common = sorted(set(runs['even']) & set(runs['irregular']))
    assert len(common) > 100
    assert runs['irregular'][common[-1]][1] < 1e-3   # held at the end of the swing
    assert any(0.0 < runs['irregular'][ms][1] < 1.0 for ms in common)   # while it closed
    for ms in common:
        assert runs['irregular'][ms][0] == pytest.approx(runs['even'][ms][0], abs=1e-9), ms


def test_without_fresh_contacts_the_gate_stays_open():
    gen = generator(omega=4.0)
    fb = SensoryFeedback(ROBOT, FeedbackGains(hold=0.3))
    skill = GaitSkill(gen, feedback=fb)
    skill.advance_to(3.0)
    assert fb.gate == 1.0 and 'contacts' in fb.stale(3.0)
    assert gen.t == pytest.approx(3.0)


def test_the_measured_hip_phase_and_the_entrainment_pull_toward_it():
    omega, amplitude = 4.0, 0.5
    for phase in (0.3, 2.0, 4.0):
        theta, dtheta = amplitude * math.cos(phase), -amplitude * omega * math.sin(phase)
        assert measured_phase(theta / amplitude, dtheta / amplitude, omega) \
            == pytest.approx(phase)
    assert entrainment_excess(2.0, omega, 1.0, 0.5) > 0.0    # the body leads: speed up
    assert entrainment_excess(2.0, omega, 0.5, 1.0) < 0.0


def test_entrainment_speeds_the_network_toward_a_body_ahead_of_it():
    gen = generator(omega=4.0, phase=1.0)
    fb = SensoryFeedback(ROBOT, FeedbackGains(entrainment=3.0))
    hips = [j for j, _ in fb._hips.values()]
    hip_b, hip_a = fb._hips['leg_b'], fb._hips['leg_a']
    to_rad = math.pi / 180.0
    amplitude = gen.hip_amplitude * to_rad
    ahead = 1.6   # the body's hip phase leads the network's by 0.6 rad
    theta9, dtheta9 = amplitude * math.cos(ahead), -amplitude * 4.0 * math.sin(ahead)
    positions, velocities = [0.0] * len(NAMES), [0.0] * len(NAMES)
    for (j, c) in (hip_b, hip_a):
        positions[j], velocities[j] = c * theta9, c * dtheta9
    joints(fb, 0.0, positions, velocities)
    fb.update(0.0, gen, 1e-3)
    assert len(hips) == 2
    assert fb.measured == pytest.approx(ahead, abs=0.1)
    assert fb.excess > 0.0 and gen.warp.bias == fb.excess


def test_the_stance_distance_is_the_hip_ahead_of_the_ankle():
    assert stance_offset(0.0, 0.0, 0.45, 0.5) == 0.0
    assert stance_offset(-0.2, 0.0, 0.45, 0.5) == pytest.approx(-0.95 * math.sin(0.2))


def test_gravity_tilts_the_hips_by_the_pitch_and_placement_moves_the_swing_thigh():
    fb = SensoryFeedback(ROBOT, FeedbackGains(gravity=1.0, placement_speed=0.5))
    fb.start(0.5)
    fb.imu(0.0, 0.1, 0.2)
    fb.odom(0.0, 0.8)
    fb.progress = math.pi   # late in the swing: the placement fully in
    shift, tilt, rate = fb.shifts(0.0, 0.6, lambda: [0.0] * len(NAMES))
    assert (tilt, rate) == (pytest.approx(0.1), pytest.approx(0.2))
    swing_hip = fb._hips[fb.swing][0]
    assert shift[swing_hip] == pytest.approx(0.5 * (0.8 - 0.6))
    assert sum(abs(s) for j, s in enumerate(shift) if j != swing_hip) == 0.0


def test_the_speed_hold_integrates_the_speed_error_within_its_limit_and_fades_without_it():
    fb = SensoryFeedback(ROBOT, FeedbackGains(speed_integral=0.1, placement_fade=0.5,
                                              timeout=1.0))
    fb.start(0.5)
    fb.progress = math.pi   # late in the swing: the placement fully in
    swing_hip = fb._hips[fb.swing][0]
    plain = lambda: [0.0] * len(NAMES)   # noqa: E731
    t = 0.0
    for _ in range(100):   # 1 s 0.2 m/s too fast: db/dt = 0.1 * 0.2
        fb.odom(t, 0.5)
        shift = fb.shifts(t, 0.3, plain, held=True)[0]
        t += 0.01
    assert fb.speed_hold == pytest.approx(0.1 * 0.2 * 0.99)
    assert shift[swing_hip] == pytest.approx(fb.speed_hold)
    assert sum(abs(s) for j, s in enumerate(shift) if j != swing_hip) == 0.0
    # a gap integrates at most SPEED_HOLD_STEP; the limit holds whatever the error
    fb.odom(t + 5.0, 1.3)
    fb.shifts(t + 5.0, 0.3, plain, held=True)
    assert fb.speed_hold == pytest.approx(0.0198 + 0.1 * 1.0 * SPEED_HOLD_STEP)
    for k in range(1, 200):
        fb.odom(t + 5.0 + 0.01 * k, 20.0)
        fb.shifts(t + 5.0 + 0.01 * k, 0.3, plain, held=True)
    assert fb.speed_hold == SPEED_HOLD_LIMIT
    # no speed commanded: it fades with SPEED_HOLD_FADE, and standing forgets it
    t = t + 5.0 + 1.99
    fb.shifts(t + 0.5, 0.0, plain, held=False)
    assert fb.speed_hold == pytest.approx(SPEED_HOLD_LIMIT * math.exp(-0.1 / SPEED_HOLD_FADE))
    fb.stand_still()
    assert fb.speed_hold == 0.0
    # stale odom: nothing integrated
    fb.shifts(t + 1.6, 0.3, plain, held=True)
    fb.shifts(t + 1.7, 0.3, plain, held=True)
    assert fb.speed_hold == 0.0 and fb.stale(t + 1.7) == ['odom']


def test_the_hips_hand_over_at_a_touchdown_without_a_jump():
    fb = SensoryFeedback(ROBOT, FeedbackGains(liftoff_blend=0.3, placement_speed=0.5,
                                              timeout=10.0))
    fb.start(0.5)
    swing, stance = fb.swing, OTHER[fb.swing]
    swing_hip, stance_hip = fb._hips[swing][0], fb._hips[stance][0]
    positions = [0.0] * len(NAMES)
    positions[swing_hip], positions[stance_hip] = 0.3, -0.2
    joints(fb, 0.0, positions)
    fb.imu(0.0, 0.1, 0.0)
    fb.odom(0.0, 0.8)
    plain = lambda: [0.0] * len(NAMES)   # noqa: E731
    fb.shifts(0.0, 0.6, plain)   # the swing's first tick: its lift-off latch
    # late in the swing the stance hip's reference is its measured angle (from the vertical)
    fb.progress = PRE_LATCH[1] * math.pi
    shift = fb.shifts(0.01, 0.6, plain)[0]
    assert shift[stance_hip] == pytest.approx(-0.2 - 0.1)
    placed = shift[swing_hip]
    assert placed == pytest.approx(0.5 * (0.8 - 0.6) * smoothstep(PRE_LATCH[1] / 0.5)
                                   + (0.3 - 0.1) * (1 - smoothstep(PRE_LATCH[1] / 0.3)))
    # the swing lands: the new swing's latch is what its reference already was, and the old
    # swing's shift fades out over HANDOVER_S
    assert fb.touchdown(swing, SWING_START[swing] + fb.lag + 0.6 * math.pi)
    assert fb.swing == stance
    for dt, left in ((0.0, 1.0), (0.5 * HANDOVER_S, 0.5), (HANDOVER_S, 0.0)):
        shift = fb.shifts(0.02 + dt, 0.6, plain)[0]
        assert shift[stance_hip] == pytest.approx(-0.2 - 0.1)
        assert shift[swing_hip] == pytest.approx(left * placed)


def test_the_shifts_fade_in_when_the_walk_begins_and_out_when_it_ends():
    fb = SensoryFeedback(ROBOT, FeedbackGains(gravity=1.0))
    law = [0.2] + [0.0] * (len(NAMES) - 1)
    assert fb.disengage(0.0) is None   # nothing engaged yet: no shift while standing
    first = fb.engage(0.01, law)       # the walk's first tick: a small share, not a jump
    assert first[0] == pytest.approx(0.2 * smoothstep(0.01 / ENGAGE_S))
    assert fb.engage(0.01, law) == first   # the same tick again (a trajectory's points)
    assert fb.engage(0.01 + 0.5 * ENGAGE_S, law)[0] == pytest.approx(
        0.2 * smoothstep(0.01 / ENGAGE_S + 0.5))
    assert fb.engage(0.02 + ENGAGE_S, law) is law   # in full: the laws' own shifts
    # the stand: the last shifts fade out over ENGAGE_S, then none
    assert fb.disengage(0.02 + 1.25 * ENGAGE_S)[0] == pytest.approx(0.2 * smoothstep(0.75))
    assert fb.disengage(0.02 + 2.0 * ENGAGE_S) is None
    # never faster than the smoothstep's steepest (1.5 / ENGAGE_S of the shift per second)
    fb = SensoryFeedback(ROBOT, FeedbackGains(gravity=1.0))
    fb.disengage(0.0)
    ts = [k * 1e-3 for k in range(1, 400)]
    ws = [fb.engage(t, law)[0] for t in ts]
    steps = [(b - a) / 1e-3 for a, b in zip(ws, ws[1:])]
    assert max(steps) <= 1.5 / ENGAGE_S * 0.2 + 1e-9 and min(steps) >= 0.0


def test_the_walks_first_tick_after_the_blend_moves_no_joint_in_one_tick():
    # the lift-off blend's offset is taken at the walk's first tick after the blend: the
    # engagement lets it in over ENGAGE_S instead of at once
    robot = load_robot_map('walker')
    names = list(robot.joint_names)
    gains = FeedbackGains(liftoff_blend=0.5, gravity=1.0, timeout=10.0)
    skill = GaitSkill(generator(omega=4.5), walking=False,
                      feedback=SensoryFeedback(robot, gains))
    fb = skill.feedback
    measured = [0.0] * len(names)
    measured[names.index('right_hip')] = measured[names.index('left_hip')] = 0.3
    previous, walking_at, fastest = None, None, 0.0
    skill.walk(True)
    k = 0
    while walking_at is None or skill.gen.t < walking_at + 2.0 * ENGAGE_S:
        k += 1
        skill.advance_to(k * 1e-3)
        fb.joints(skill.gen.t, names, measured, [0.0] * len(names))
        fb.imu(skill.gen.t, 0.0, 0.0)
        theta, dtheta = skill.output_in('rad')
        position = skill.joint_references(robot, theta, dtheta)[0]
        if previous is not None:
            fastest = max(fastest, max(abs(a - b) for a, b in zip(position, previous)) / 1e-3)
        previous = position
        if walking_at is None and not skill.in_transition:
            walking_at = skill.gen.t
            assert fb._latch is not None and abs(fb._latch) > 0.1   # 100 rad/s in one tick
    assert fastest < max(robot.velocity_limit), fastest


def test_a_trajectorys_points_take_the_ticks_corrections_and_leave_the_laws_alone():
    robot = load_robot_map('walker')
    names = list(robot.joint_names)
    gains = FeedbackGains(liftoff_blend=0.5, gravity=1.0, placement_speed=0.5, timeout=10.0)
    skill = GaitSkill(generator(omega=4.5), feedback=SensoryFeedback(robot, gains))
    fb = skill.feedback
    measured = [0.0] * len(names)
    measured[names.index('right_hip')] = 0.3
    for k in range(1, 400):   # past the engagement, with a lift-off offset taken
        skill.advance_to(k * 1e-3)
        fb.joints(skill.gen.t, names, measured, [0.0] * len(names))
        fb.imu(skill.gen.t, 0.1, 0.2)
        fb.odom(skill.gen.t, 0.5)
        theta, dtheta = skill.output_in('rad')
        skill.joint_references(robot, theta, dtheta)
    shift, tilt, tilt_rate = skill._corrections[1:]
    assert fb._latch is not None and any(shift) and tilt == pytest.approx(0.1)
    # a new swing has begun since the tick (a touchdown between ticks): its offset is the
    # next tick's to take, from the tick's own positions, not from a point of the future
    fb._latch = None
    state = dict(vars(fb))
    future = [th + 0.2 for th in theta], [2.0 * v for v in dtheta]
    planned = skill.planned_references(robot, *future)
    assert planned == robot.map_lists(*future, shift, tilt, tilt_rate)
    assert vars(fb) == state
    # without feedback, the map's own
    plain = GaitSkill(generator(omega=4.5))
    assert plain.planned_references(robot, *future) == robot.map_lists(*future)


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, 1e9, True, '0.1', None])
def test_bad_samples_are_refused_and_never_used(bad):
    fb = SensoryFeedback(ROBOT, FeedbackGains(gravity=1.0))
    with pytest.raises(FeedbackRefused):
        fb.imu(0.0, bad, 0.0)
    with pytest.raises(FeedbackRefused):
        fb.odom(0.0, bad)
    positions = [0.0] * len(NAMES)
    positions[0] = bad
    with pytest.raises(FeedbackRefused):
        joints(fb, 0.0, positions)
    assert not fb.fresh('imu', 0.0) and not fb.fresh('joints', 0.0)


def test_a_stale_input_switches_its_terms_off():
    fb = SensoryFeedback(ROBOT, FeedbackGains(gravity=1.0, timeout=0.1))
    fb.imu(1.0, 0.2, 0.0)
    assert fb.shifts(1.05, None, lambda: [0.0] * len(NAMES))[1] == pytest.approx(0.2)
    assert fb.stale(1.05) == []
    assert fb.shifts(1.2, None, lambda: [0.0] * len(NAMES))[1] == 0.0
    assert fb.stale(1.2) == ['imu']


def test_a_joint_states_sample_needs_the_hips():
    fb = SensoryFeedback(ROBOT, FeedbackGains(entrainment=1.0))
    with pytest.raises(FeedbackRefused, match='hips'):
        fb.joints(0.0, ['right_knee'], [0.0], [0.0])
    with pytest.raises(FeedbackRefused, match='as many'):
        fb.joints(0.0, NAMES, [0.0], [0.0])

"""
The walking skill of ``cpg_node`` over real DDS: walk service, speed, phase, diagnostics.

``~/walk``, ``cmd_vel``, ``gait_phase``, ``touchdown/leg_a|leg_b`` and ``/diagnostics``.
Every test starts its own node in its own namespace at ω ≥ 2 rad/s so that cycles are
short, talks to it from the session's probe node and measures what comes back on the wire.
"""

import math
import threading
import time

from conftest import Diagnostics
from conftest import log_time
from conftest import report
from conftest import TIMEOUT
from conftest import values
from conftest import wait_until
from cpg_gait.core.analysis import cycle_table
from cpg_gait.core.kinematics import step_length
import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

HIP = 1
STAND = np.radians([3.0, 0.0, -3.0])
TWO_PI = 2 * math.pi


# -- helpers ---------------------------------------------------------------------------------

def wrap(angle):
    """Return ``angle`` wrapped to [−π, π)."""
    return (angle + math.pi) % TWO_PI - math.pi


def arrays(messages):
    """Return (stamps [s, wall clock], positions (n, 3), velocities (n, 3)) of JointStates."""
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in messages])
    position = np.array([list(m.position) for m in messages], float)
    velocity = np.array([list(m.velocity) for m in messages], float)
    return t, position, velocity


def start(ros, launch_node, namespace, *params):
    """Start cpg_node in ``namespace`` with ``-p`` ``params``; return (process, recorder)."""
    recorder = ros.recorder(f'{namespace}/joint_references')
    args = ['--ros-args', '-r', f'__ns:={namespace}']
    for param in params:
        args += ['-p', param]
    process = launch_node(*args, label=namespace.strip('/'))
    recorder.wait_for(1)
    return process, recorder


def wait_span(recorder, since, seconds):
    """Wait until the references stamped after ``since`` [wall s] span ``seconds``."""
    def spanned():
        times = [stamp(m) for m in recorder.messages() if stamp(m) >= since]
        return len(times) > 1 and times[-1] - times[0] >= seconds
    wait_until(spanned, TIMEOUT + seconds, f'{seconds:g} s of references', poll=0.05)
    return arrays([m for m in recorder.messages() if stamp(m) >= since])


def fastest_ratio(t, values, walking):
    """
    Return the largest ratio, joint by joint, of |Δvalues/Δt| outside ``walking`` to inside it.

    ``walking`` masks the samples; an interval counts where its later sample lies.
    """
    rate = np.abs(np.diff(values, axis=0)) / np.diff(t)[:, None]
    inside = walking[1:]
    return (rate[~inside].max(axis=0) / rate[inside].max(axis=0)).max()


def stamp(msg):
    """Return the stamp of a message in wall-clock seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def call_walk(ros, namespace, walking):
    """Call ``~/walk`` of the node in ``namespace``; return (wall time of the call, response)."""
    from std_srvs.srv import SetBool
    client = ros.node.create_client(SetBool, f'{namespace}/cpg_node/walk')
    try:
        assert client.wait_for_service(timeout_sec=TIMEOUT), 'no ~/walk service'
        called = time.time()
        # a repeated ~/walk changes nothing: sent again if its answer is lost
        response = ros.answered(lambda: client.call_async(SetBool.Request(data=walking)),
                                what='an answer of ~/walk')
    finally:
        ros.node.destroy_client(client)
    return called, response


def hip_amplitude_and_period(t, position, velocity, max_gap=0.05):
    """
    Return the hip amplitudes and periods [rad, s] of the complete cycles received whole.

    A cycle with a gap of more than ``max_gap`` s between received messages (a recorder
    starved on a loaded machine) is left out: its extremes may be among the missing.
    """
    table = cycle_table(t, position, velocity)
    whole = [k for k, (a, T) in enumerate(zip(table['start'], table['period']))
             if np.diff(t[(t >= a - 0.05) & (t <= a + T + 0.05)]).max() <= max_gap]
    return table['hip_amplitude'][whole], table['period'][whole]


def wait_cycles(recorder, since, count):
    """Wait for ``count`` whole hip cycles stamped after ``since``; return their (A, T)."""
    def cycles():
        t, position, velocity = arrays([m for m in recorder.messages() if stamp(m) >= since])
        if len(t) < 3:
            return None
        amplitude, periods = hip_amplitude_and_period(t, position, velocity)
        return (amplitude, periods) if amplitude.size >= count else None
    return wait_until(cycles, 3 * TIMEOUT, f'{count} whole hip cycles', poll=0.1)


# -- walk and stand --------------------------------------------------------------------------

def test_walk_service_starts_and_stops_the_gait_smoothly_and_in_time(ros, launch_node):
    ns, omega, transition = '/skill_walk', 4.0, 0.5
    period = TWO_PI / omega
    process, recorder = start(ros, launch_node, ns, f'omega:={omega}', 'start_walking:=false',
                              f'transition_time:={transition}')
    t, position, velocity = wait_span(recorder, 0.0, 0.3)
    np.testing.assert_allclose(position, np.tile(STAND, (len(t), 1)), atol=1e-12)
    np.testing.assert_array_equal(velocity, 0.0)

    started, response = call_walk(ros, ns, True)
    assert response.success and response.message == 'starting to walk'
    settle = transition + 2 * period
    # two whole cycles received after the settling, however long a loaded machine takes
    amplitude, _ = wait_cycles(recorder, started + settle, 2)
    report('~/walk true: hip amplitude 2 cycles + transition_time later',
           f'{amplitude.min():.4f} .. {amplitude.max():.4f} rad (asked 0.8727)')
    np.testing.assert_allclose(amplitude, 0.8727, rtol=0.03)

    stopped, response = call_walk(ros, ns, False)
    assert response.success and response.message == 'stopping'
    t, position, velocity = wait_span(recorder, stopped - 3 * period,
                                      3 * period + transition + 1.5 * period)
    walking = t < stopped
    ratio = fastest_ratio(t, position, walking)
    accel_ratio = fastest_ratio(t, velocity, walking)
    done = np.flatnonzero(np.all(np.abs(position - STAND) < 1e-9, axis=1)
                          & np.all(velocity == 0.0, axis=1) & ~walking)
    assert done.size, 'the standing posture was not reached'
    took = t[done[0]] - log_time(process.stderr, '~/walk false: stopping')   # node clock
    report('~/walk false: fastest joint while stopping / fastest while walking',
           f'{ratio:.3f} (largest acceleration ratio {accel_ratio:.3f})')
    report('~/walk false: posture reached after', f'{took:.3f} s (transition_time '
           f'{transition} s + one hip cycle {period:.3f} s allowed)')
    assert ratio < 1.5
    assert accel_ratio < 3.0, 'velocities jumped'
    assert took <= transition + period
    assert np.all(np.abs(position[done[0]:] - STAND) < 1e-9)

    _, response = call_walk(ros, ns, False)
    assert response.success and response.message == 'already standing'


# -- cmd_vel ---------------------------------------------------------------------------------

class Commander:
    """Publish cmd_vel at 20 Hz from a thread while ``speed`` is not None."""

    def __init__(self, ros, topic):
        from geometry_msgs.msg import Twist
        self.msg_type = Twist
        self.publisher = ros.publisher(topic, Twist)
        self.speed = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.wait(0.05):
            if self.speed is not None:
                msg = self.msg_type()
                msg.linear.x = float(self.speed)
                self.publisher.publish(msg)

    def close(self):
        """Stop the thread."""
        self._stop.set()
        self._thread.join(5.0)


def test_cmd_vel_sets_the_speed_and_its_timeout_stands(ros, launch_node):
    ns, transition = '/skill_cmd_vel', 0.3
    # while the speeds are measured a sender starved by a busy machine must not time out
    # (it would stand between the cycles); the 0.5 s timeout is set for the stop below
    process, recorder = start(ros, launch_node, ns, 'omega:=4.0', 'cmd_vel_enabled:=true',
                              f'transition_time:={transition}', 'cmd_vel_timeout:=10.0')
    commander = Commander(ros, f'{ns}/cmd_vel')
    try:
        for v in (0.3, 0.6):
            commander.speed = v
            words = f'cmd_vel {v:.4g} m/s: '
            wait_until(lambda: words in process.stderr, TIMEOUT, f'cmd_vel {v} taken')
            commanded = log_time(process.stderr, words)   # the node's clock, as the stamps
            # settle on the references' own cadence: the ramp, then one cycle at about
            # ω = π sqrt(v / 0.29); measure three whole cycles received after that (however
            # long a loaded machine makes the test wait for them)
            period = TWO_PI / (math.pi * math.sqrt(v / 0.2906))
            amplitude, periods = wait_cycles(recorder, commanded + transition + period, 3)
            measured = step_length(amplitude) * 2 / periods
            report(f'cmd_vel {v} m/s: speed measured from the references',
                   f'{measured.min():.4f} .. {measured.max():.4f} m/s '
                   f'({100 * (measured.mean() / v - 1):+.2f} %), hip amplitude '
                   f'{amplitude.mean():.4f} rad, period {periods.mean():.4f} s')
            assert measured.size >= 2
            np.testing.assert_allclose(measured, v, rtol=0.03)
        assert 'no cmd_vel for' not in process.stderr
        client = ros.parameter_client(f'{ns}/cpg_node')
        assert ros.set_parameters(client, {'cmd_vel_timeout': 0.5})[0].successful
        commander.speed = None
        silent, received = time.time(), time.monotonic()
        words = 'no cmd_vel for 0.5 s: stopping'
        before = process.stderr.count(words)   # a starved sender may have timed out before
        wait_until(lambda: process.stderr.count(words) > before, TIMEOUT,
                   'the cmd_vel timeout')
        timed_out = log_time(process.stderr, words, last=True)   # the node's clock

        def standing_since():
            # only what arrived after the silence: scanning all the run's references at
            # every poll held the GIL from the thread that receives them
            return [stamp(m) for m in recorder.messages(since=received)
                    if stamp(m) >= timed_out
                    and np.all(np.abs(np.array(m.position) - STAND) < 1e-9)]

        def why():
            last = recorder.last()
            newest = (f'the newest reference received is stamped {stamp(last):.3f} at '
                      f'{list(np.round(last.position, 4))}, received '
                      f'{time.monotonic() - recorder.items()[-1][0]:.3f} s ago, '
                      f'{recorder.subscription.get_publisher_count()} publisher(s) matched'
                      if last else 'no reference')
            return (f'the standing posture after the timeout at {timed_out:.3f}; {newest}; '
                    f'the node said:\n{process.stderr[-3000:]}')

        standing = wait_until(standing_since, TIMEOUT, why, poll=0.05)
        took = standing[0] - timed_out
        report('cmd_vel silent: posture reached after', f'{took:.3f} s after the timeout '
               f'(the last cmd_vel sent {timed_out - silent:+.3f} s before it)')
        assert took <= transition + period   # after the timeout, a stop as ~/walk false
        commander.speed = 0.0   # linear.x = 0 stands: still standing, nothing refused
        commander.speed = 50.0  # beyond the reach: clamped, walks
        wait_until(lambda: 'clamped to' in process.stderr, TIMEOUT, 'the clamp WARN')
        for bad, words in ((-0.2, 'forward only'), (math.nan, 'finite')):
            commander.speed = bad
            wait_until(lambda: words in process.stderr, TIMEOUT, f'the refusal of {bad}')
    finally:
        commander.close()
    assert '[WARN]' in process.stderr.split('clamped to')[0].rsplit('\n', 1)[-1]


def test_a_speed_held_by_placement_keeps_the_gait_and_is_clamped(ros, launch_node):
    # placement_speed_max > 0 (the free walker's map sets it): cmd_vel is the placement's
    # v_ref, omega and hip_amplitude stay
    ns = '/skill_placement'
    process, recorder = start(ros, launch_node, ns, 'omega:=4.0', 'cmd_vel_enabled:=true',
                              'placement_speed_max:=0.4', 'cmd_vel_timeout:=10.0')
    commander = Commander(ros, f'{ns}/cmd_vel')
    try:
        commander.speed = 0.3
        words = 'cmd_vel 0.3 m/s: held by foot placement at omega 4 rad/s'
        wait_until(lambda: words in process.stderr, TIMEOUT, 'the held speed')
        commander.speed = 0.9
        wait_until(lambda: 'clamped to 0.4 m/s' in process.stderr, TIMEOUT, 'the clamp')
        assert 'beyond the reachable 0 .. 0.4 m/s' in process.stderr
        since = log_time(process.stderr, 'clamped to 0.4 m/s')
        amplitude, periods = wait_cycles(recorder, since, 2)
        np.testing.assert_allclose(amplitude, 0.8727, rtol=0.01)   # the default A_h
        np.testing.assert_allclose(periods, TWO_PI / 4.0, rtol=0.01)
        client = ros.parameter_client(f'{ns}/cpg_node')
        assert ros.set_parameters(client, {'placement_speed_max': 0.0})[0].successful
        wait_until(lambda: 'placement_speed_max 0' in process.stderr, TIMEOUT,
                   'the policy change')
    finally:
        commander.close()
    assert 'Traceback' not in process.stderr


# -- gait phase and touchdowns ---------------------------------------------------------------

def own_phase(position, velocity, omega):
    """Return the hip's own phase from θ9 and θ̇9 (rad, rad/s) at hip frequency ω."""
    return np.arctan2(-velocity[:, HIP] / omega, position[:, HIP]) % TWO_PI


def test_gait_phase_is_the_hip_phase_and_a_touchdown_resets_it(ros, launch_node):
    from std_msgs.msg import Bool, Float64
    ns, omega = '/skill_phase', 4.0
    period = TWO_PI / omega
    diagnostics = Diagnostics(ros, f'{ns}/cpg_node')
    phases = ros.recorder(f'{ns}/gait_phase', Float64)
    process, recorder = start(ros, launch_node, ns, f'omega:={omega}',
                              'phase_reset_gain:=1.0')
    t, position, velocity = wait_span(recorder, 0.0, 2.1 * period)
    # gait_phase messages are those of the joint states, tick by tick: find where 50 recent
    # joint states sit in the gait_phase sequence (whose last ones may still be on the way)
    theirs = np.array([m.data for m in phases.messages()])
    mine = own_phase(position, velocity, omega)[-60:-10]
    error = min(np.abs(wrap(theirs[k:k + 50] - mine)).max()
                for k in range(len(theirs) - 49))
    report('gait_phase against atan2(-dtheta9/omega, theta9) of the same tick',
           f'{error:.2e} rad')
    assert error < 1e-6
    assert np.all((theirs >= 0) & (theirs < TWO_PI))
    phase = own_phase(position, velocity, omega)   # 0 at the hip maximum, pi at the minimum
    assert abs(wrap(phase[np.argmax(position[:, HIP])])) < 0.05
    assert abs(wrap(phase[np.argmin(position[:, HIP])] - math.pi)) < 0.05
    assert np.all(np.diff(np.unwrap(phase)) > 0)   # increasing with time

    # a touchdown of leg B 0.3 rad before its phase 0, then a bounce right after it
    publisher = ros.publisher(f'{ns}/touchdown/leg_b', Bool)
    publisher.publish(Bool(data=False))
    last = recorder.messages()[-1]
    _, p, v = arrays([last])
    early = ((TWO_PI - 0.3) - own_phase(p, v, omega)[0]) % TWO_PI / omega
    fire_at = stamp(last) + early + (0.0 if early > 0.2 else period)
    time.sleep(max(fire_at - time.time(), 0.0))
    fired = time.time()
    publisher.publish(Bool(data=True))
    publisher.publish(Bool(data=False))   # contact bounce: the edge again at once, ignored
    publisher.publish(Bool(data=True))
    words = 'touchdown leg_b: phase moved by '
    wait_until(lambda: words in process.stderr, TIMEOUT, 'the touchdown')
    shift = float(process.stderr.split(words)[1].split()[0])
    t, position, velocity = wait_span(recorder, 0.0, fired - stamp(recorder.messages()[0])
                                      + 2.2 * period)
    phase = own_phase(position, velocity, omega)
    before = np.flatnonzero(t < fired)
    after = np.flatnonzero(t >= fired)
    # without the reset the phase would go on at about ω (uniform to 0.007 rad at ω = 4)
    unshifted = wrap(phase[after] - (phase[before[-1]] + omega * (t[after] - t[before[-1]])))
    shifted = wrap(unshifted - shift)
    # the reset is spread over half a hip cycle (core.phase_warp): from where the phase starts
    # to leave its unshifted course, it arrives within half a cycle and never jumps
    moved = np.flatnonzero(np.abs(unshifted) > 0.005)
    assert moved.size
    first = moved[0]
    arrived = np.flatnonzero(t[after] >= t[after][first] + 0.5 * period)
    assert arrived.size > 20
    report('touchdown of leg B, gain 1: shift; off the expected phase half a cycle later by',
           f'{shift:+.4f} rad; {shifted[arrived[0]]:+.4f} rad (its phase started to move '
           f'{1e3 * (t[after][first] - fired):.1f} ms after the touchdown was sent)')
    # 0.3 rad less the delays of the sleep and of the delivery (large on a loaded machine)
    assert abs(shift) > 0.05
    assert np.all(np.abs(unshifted[:first]) < 0.02), 'the phase moved before the touchdown'
    assert np.all(np.abs(shifted[arrived[:20]]) < 0.02)
    # no jump: the walk/stand rule, every joint at most 1.5× its largest walking speed, on the
    # positions and their stamps (the phase read through the published velocities cannot say
    # it: they carry the warp's rate r, so atan2 turns at up to r²ω where the hip crosses zero)
    ratio = fastest_ratio(t, position, t < fired)
    report('touchdown of leg B, gain 1: fastest joint during the reset / fastest walking',
           f'{ratio:.3f}')
    assert ratio < 1.5
    assert np.all(np.diff(np.unwrap(phase[after])) > 0), 'the phase went back'
    # the whole network moved along its orbit: the hip's amplitude sqrt(θ9² + (θ̇9/ω)²)
    # stays that of the gait (the core's tests check every half-cycle amplitude)
    # (from the positions: the published velocities carry the warp's rate, as the
    # derivative of the positions published must)
    assert np.abs(position[after, HIP]).max() == pytest.approx(
        np.abs(position[before, HIP]).max(), rel=0.05)
    status = diagnostics.wait_for(lambda s: values(s)['touchdowns_ignored'] == '1',
                                  'the bounce in the diagnostics')
    assert values(status)['touchdowns_used'] == '1'


# -- diagnostics -----------------------------------------------------------------------------

def test_diagnostics_say_ok_warn_and_error(ros, launch_node):
    from diagnostic_msgs.msg import DiagnosticStatus
    from sensor_msgs.msg import JointState
    ns = '/skill_diag'
    diagnostics = Diagnostics(ros, f'{ns}/cpg_node')
    process, recorder = start(ros, launch_node, ns, 'omega:=2.0', 'publish_rate:=50.0',
                              'max_perturbation_velocity:=4.0')
    ok = diagnostics.wait_for(lambda s: s.level == DiagnosticStatus.OK, 'an OK status')
    keys = set(values(ok))
    assert {'achieved_rate_hz', 'omega_rad_s', 'hip_amplitude_rad', 'state', 'transition',
            'phase_rad', 'perturbations_applied', 'perturbations_refused',
            'touchdowns_used', 'guard_trips'} <= keys
    assert values(ok)['state'] == 'walking' and float(values(ok)['omega_rad_s']) == 2.0
    report('diagnostics: achieved rate at publish_rate 50 Hz',
           f'{values(ok)["achieved_rate_hz"]} Hz')

    client = ros.parameter_client(f'{ns}/cpg_node')
    refused_at = time.monotonic()
    [result] = ros.set_parameters(client, {'omega': -1.0})
    assert not result.successful
    warn = diagnostics.wait_for(lambda s: s.level == DiagnosticStatus.WARN, 'a WARN status',
                                since=refused_at)
    assert 'refused' in warn.message and values(warn)['changes_refused'] == '1'

    # A kick beyond the limits is refused and counted.
    publisher = ros.publisher(f'{ns}/perturbation', JointState)
    publisher.publish(JointState(name=['hip'], velocity=[20.0]))
    refused = diagnostics.wait_for(lambda s: values(s)['perturbations_refused'] == '1',
                                   'the refused kick counted')
    assert refused.level == DiagnosticStatus.WARN
    assert values(refused)['guard_trips'] == '0'

    # A guard trip for real: a +4 rad/s hip kick at full speed (allowed by
    # max_perturbation_velocity 4, which widens the guard to hold it) swings the hip to
    # about 160 deg in its phase plane; taking the kick limits back to 0 narrows the guard to
    # 3 x 50 deg = 150 deg, and the next tick finds the state beyond it.
    wait_until(lambda: recorder.messages()[-1:] and
               recorder.messages()[-1].velocity[HIP] > 0.9 * 0.8727 * 2.0,
               TIMEOUT, 'the hip at full speed', poll=0.001)
    kicked_at = time.monotonic()
    publisher.publish(JointState(name=['hip'], velocity=[4.0]))
    wait_until(lambda: 'perturbation applied' in process.stderr, TIMEOUT, 'the kick applied')
    ros.set_parameters(client, {'max_perturbation_velocity': 0.0,
                                'max_perturbation_position': 0.0}, atomic=True)
    error = diagnostics.wait_for(lambda s: s.level == DiagnosticStatus.ERROR,
                                 'an ERROR status', since=kicked_at)
    assert 'guard' in error.message and int(values(error)['guard_trips']) >= 1
    assert values(error)['perturbations_applied'] == '1'
    statuses = [s.level for _, s in diagnostics.statuses(since=kicked_at)]
    report('diagnostics levels seen', f'OK, WARN after a refused change, ERROR after a '
           f'guard trip ({len(statuses)} statuses since the kick)')


def test_a_standing_posture_beyond_the_bounds_stops_the_start(launch_node, tmp_path):
    import yaml
    from cpg_gait.core.network import default_network_path
    data = yaml.safe_load(default_network_path().read_text())
    for osc, value in zip(data['oscillators'], (3.0, 1000.0, -3.0)):
        osc['stand'] = value
    path = tmp_path / 'bad_stand.yaml'
    path.write_text(yaml.safe_dump(data))
    process = launch_node('--ros-args', '-r', '__ns:=/skill_bad_stand',
                          '-p', f'network_file:={path}', label='bad_stand')
    assert process.wait() == 1
    assert 'stand angle of theta9' in process.stderr and 'Traceback' not in process.stderr


def test_with_a_robot_map_the_robot_stands_too(ros, launch_node):
    from trajectory_msgs.msg import JointTrajectory
    ns = '/skill_robot'
    commands = ros.recorder(f'{ns}/joint_commands')
    trajectories = ros.recorder(f'{ns}/walker_trajectory', JointTrajectory)
    start(ros, launch_node, ns, 'robot_file:=walker_boom', 'start_walking:=false',
          'trajectory_topic:=walker_trajectory')
    commands.wait_for(20)
    trajectories.wait_for(3)
    _, position, velocity = arrays(commands.messages())
    assert np.all(position == position[0]) and np.all(velocity == 0.0)
    for trajectory in trajectories.messages():   # the look-ahead stands as well
        for point in trajectory.points:
            np.testing.assert_allclose(point.positions, position[0], atol=1e-12)
            np.testing.assert_allclose(point.velocities, 0.0, atol=1e-12)
    called, response = call_walk(ros, ns, True)
    assert response.success

    def walking_again():
        # a joint moving by more than 0.1 rad, on the commands stamped after the call (the
        # ramp begins when the node takes the call, which a loaded machine makes later)
        moved = [m.position for m in commands.messages() if stamp(m) >= called]
        return len(moved) > 1 and np.ptp(np.array(moved), axis=0).max() > 0.1
    wait_until(walking_again, TIMEOUT, 'the commands walking again', poll=0.05)

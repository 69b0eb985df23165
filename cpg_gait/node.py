"""
The ROS 2 node ``cpg_node``: hip and knee joint references from the pattern generator.

A thin shell around :class:`~cpg_gait.pattern_generator.PatternGenerator`: a timer advances the
core to the node clock and publishes ``sensor_msgs/msg/JointState`` on ``joint_references``;
parameters change the gait while it runs; ``perturbation`` messages kick the oscillators.
The walking skill (:class:`~cpg_gait.skill.GaitSkill`) adds the service ``~/walk``, the
``cmd_vel`` speed command, ``gait_phase``, touchdown phase resetting
(``touchdown/leg_a``, ``touchdown/leg_b``) and a 1 Hz status on ``/diagnostics``.
All the mathematics is in the core, all the checks of what comes in are in
:mod:`cpg_gait.inputs`.

Units (REP 103): parameters and messages are in rad, rad/s, Hz and s. The network is
integrated in its own unit (degrees for the paper's preset, see ``config/hip_knee.yaml``)
and converted only here, at the boundary.

Run it with ``ros2 run cpg_gait cpg_node [--executor single|events] [--ros-args ...]``.
"""

import argparse
import math
import signal
import sys
import threading
import time

from cpg_gait.inputs import check_parameter
from cpg_gait.inputs import InputError
from cpg_gait.inputs import JOINT_COUNT
from cpg_gait.inputs import PARAMETERS
from cpg_gait.inputs import parse_perturbation
from cpg_gait.inputs import SPECS
from cpg_gait.kinematics import step_length
from cpg_gait.network import ConfigError
from cpg_gait.network import default_network_path
from cpg_gait.network import load_network
from cpg_gait.network import unit_factor
from cpg_gait.pattern_generator import PatternGenerator
from cpg_gait.phase_reset import PhaseReset
from cpg_gait.skill import GaitSkill
from cpg_gait.skill import SpeedRefused
from cpg_gait.speed import SpeedPolicy
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from geometry_msgs.msg import Twist
from rcl_interfaces.msg import FloatingPointRange
from rcl_interfaces.msg import ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.exceptions import InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.executors import SingleThreadedExecutor
from rclpy.logging import get_logger
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

NODE_NAME = 'cpg_node'
OUTPUT_TOPIC = 'joint_references'
PERTURBATION_TOPIC = 'perturbation'
PHASE_TOPIC = 'gait_phase'
CMD_VEL_TOPIC = 'cmd_vel'
TOUCHDOWN_TOPICS = {'leg_a': 'touchdown/leg_a', 'leg_b': 'touchdown/leg_b'}
DIAGNOSTICS_TOPIC = '/diagnostics'
#: Diagnostics: period [s], the rate below which it warns, how long a refusal or trip counts.
DIAGNOSTICS_PERIOD = 1.0
RATE_WARN_FRACTION = 0.9
RECENT_S = 10.0
QUEUE_DEPTH = 10
#: Minimum interval [s] between two log lines of the same kind of refusal.
THROTTLE_S = 1.0
EXECUTORS = ('single', 'events')

_TYPES = {
    'double': ParameterType.PARAMETER_DOUBLE,
    'bool': ParameterType.PARAMETER_BOOL,
    'string': ParameterType.PARAMETER_STRING,
    'string_array': ParameterType.PARAMETER_STRING_ARRAY,
}


class StartupError(Exception):
    """The node cannot start; the message is the one line to log."""


def descriptor(spec):
    """Return the ``ParameterDescriptor`` of a :class:`~cpg_gait.inputs.ParameterSpec`."""
    unit = f' Unit: {spec.unit}.' if spec.unit else ''
    result = ParameterDescriptor(
        name=spec.name, type=_TYPES[spec.kind], description=spec.description + unit,
        read_only=spec.read_only)
    if spec.kind == 'double':
        result.floating_point_range = [
            FloatingPointRange(from_value=spec.low, to_value=spec.high, step=0.0)]
        result.additional_constraints = (
            f'finite, {spec.low!r} <= value <= {spec.high!r} {spec.unit}'.rstrip())
    elif spec.kind == 'string_array':
        result.additional_constraints = f'exactly {JOINT_COUNT} unique non-empty names'
    return result


def _reason(error, name):
    """Return the reason of an rclpy parameter exception without its wrapping."""
    text = str(error)
    if text.endswith(f': {name}'):
        text = text[:-len(name) - 2]
    marker = 'Reason: '
    return text[text.index(marker) + len(marker):] if marker in text else text


def _degrees(angle_rad):
    return math.degrees(angle_rad)


class CpgNode(Node):
    """
    The pattern generator as a node: parameters in, joint references out.

    Create it, add it to an executor, then call :meth:`start` (the timer is created after
    ``add_node``, which the EventsExecutor needs). Raises :class:`StartupError` for a bad
    start-up parameter or network file (the node is destroyed first).
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise

    # -- construction ----------------------------------------------------------------------

    def _setup(self):
        self._gen = None
        self._timer = None
        self._t0_ns = None
        self._recoveries = 0
        self._refusal = None
        self._throttle = {}  # kind of log line -> (time of the last one, lines held back)
        self._refusals, self._refusal_ns = 0, None  # changes refused, when the last was
        # Registered before the declarations, so that start-up values (-p, --params-file)
        # are checked exactly as later changes are.
        self.add_pre_set_parameters_callback(self._warn_refusals)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        for spec in PARAMETERS:
            self._refusal = None
            try:
                self.declare_parameter(spec.name, spec.default, descriptor(spec))
            except (InvalidParameterValueException, InvalidParameterTypeException) as err:
                reason = self._refusal or _reason(err, spec.name)
                raise StartupError(f'invalid start-up parameter {spec.name}: {reason}') \
                    from None
        value = {spec.name: self.get_parameter(spec.name).value for spec in PARAMETERS}

        path = value['network_file'] or None
        try:
            self._network_path = str(path or default_network_path())
            self._network = load_network(path)
        except ConfigError as err:
            raise StartupError(f'cannot load the network: {err}') from None
        if self._network.size != JOINT_COUNT or self._network.hip is None:
            raise StartupError(
                f'network {self._network_path!r} has {self._network.size} oscillators '
                f'{list(self._network.names)} and hip {self._network.hip!r}: cpg_node needs '
                f'{JOINT_COUNT} (theta3, theta9, theta12) with a hip oscillator')
        self._to_network = unit_factor('rad', self._network.unit)
        try:
            self._gen = PatternGenerator(
                self._network, omega=value['omega'],
                hip_amplitude=value['hip_amplitude'] * self._to_network,
                dt=value['integration_step'], transition_time=value['transition_time'],
                start='limit-cycle')
        except ConfigError as err:
            raise StartupError(f'the pattern generator refuses the start-up gait: {err}') \
                from None
        try:
            self._skill = GaitSkill(
                self._gen, walking=value['start_walking'],
                speed_policy=SpeedPolicy(walk_ratio=value['walk_ratio']),
                phase_reset=PhaseReset(value['phase_reset_gain'], value['max_phase_reset']))
        except ConfigError as err:
            raise StartupError(f'the standing posture cannot be used: {err}') from None
        self._joint_names = list(value['joint_names'])
        self._perturbation_enabled = value['perturbation_enabled']
        self._max_position = value['max_perturbation_position']
        self._max_velocity = value['max_perturbation_velocity']
        self._rate = value['publish_rate']

        self._publisher = self.create_publisher(JointState, OUTPUT_TOPIC, QUEUE_DEPTH)
        self._subscription = self.create_subscription(
            JointState, PERTURBATION_TOPIC, self._on_perturbation, QUEUE_DEPTH)
        self._setup_skill(value)
        self.get_logger().info(
            f'gait: omega {self._gen.omega:.4g} rad/s (hip period about '
            f'{2.0 * math.pi / self._gen.omega:.3f} s), {self._gait_words()}, '
            f'{self._rate:g} Hz on {self._publisher.topic_name}, network '
            f'{self._network_path} (integrated in {self._network.unit}, published in rad), '
            f'joints {self._joint_names}')

    def _gait_words(self, hip_amplitude_rad=None):
        amplitude = (self.get_parameter('hip_amplitude').value if hip_amplitude_rad is None
                     else hip_amplitude_rad)
        return (f'hip amplitude {_degrees(amplitude):.2f} deg ({amplitude:.4f} rad), '
                f'step length {step_length(amplitude):.3f} m')

    def start(self):
        """Create the publishing timer (call after the node was added to its executor)."""
        self._make_timer()

    def _make_timer(self):
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(1.0 / self._rate, self._tick)

    # -- parameters ------------------------------------------------------------------------

    def _warn_refusals(self, parameters):
        """
        Log a WARN for each change that will be refused (pre-set callback); change nothing.

        rclpy applies the descriptors (type, range, read-only) before the on-set callback and
        refuses with its own reason without calling it: the warning is logged here, where
        every requested change passes. The core's refusals are logged by the on-set callback.
        """
        for parameter in parameters:
            if parameter.name not in SPECS:
                continue
            if SPECS[parameter.name].read_only:
                reason = f'{parameter.name} is read-only (set it at start-up)'
            else:
                try:
                    check_parameter(parameter.name, parameter.value)
                    continue
                except InputError as err:
                    reason = str(err)
            self._note_refusal()
            self.get_logger().warning(f'parameter change refused: {reason}')
        return parameters

    def _check_parameters(self, parameters):
        """Validate a set of parameters as a whole (on-set callback); change nothing."""
        own = {p.name: p.value for p in parameters if p.name in SPECS}
        try:
            for name, value in own.items():
                check_parameter(name, value)
        except InputError as err:  # already logged by _warn_refusals (or at start-up)
            self._refusal = str(err)
            return SetParametersResult(successful=False, reason=str(err))
        if self._gen is not None and ('omega' in own or 'hip_amplitude' in own):
            try:
                self._gen.check_target(omega=own.get('omega'),
                                       hip_amplitude=own.get('hip_amplitude'), unit='rad')
            except ConfigError as err:
                reason = f'the pattern generator refuses this gait: {err}'
                self._note_refusal()
                self.get_logger().warning(f'parameter change refused: {reason}')
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        """Apply accepted parameters (post-set callback); nothing to do while declaring."""
        if self._gen is None:
            return
        changed = {p.name: p.value for p in parameters}
        log = self.get_logger()
        if 'use_sim_time' in changed:
            self._t0_ns = None  # re-base on the next tick: the gait continues, no jump
            log.info(f'use_sim_time {changed["use_sim_time"]}: clock re-based')
        if 'transition_time' in changed:
            self._gen.transition_time = changed['transition_time']
            log.info(f'transition_time {changed["transition_time"]:g} s')
        self._apply_skill_parameters(changed)
        target = {k: changed[k] for k in ('omega', 'hip_amplitude') if k in changed}
        if target and self._cmd_vel_enabled:
            log.info('omega/hip_amplitude stored: cmd_vel sets the gait while '
                     'cmd_vel_enabled is true')
        elif target:
            try:
                self._gen.set_target(unit='rad', **target)
            except ConfigError as err:  # checked in _check_parameters: should not happen
                log.error(f'gait change failed after it was accepted: {err}')
            else:
                omega = self.get_parameter('omega').value
                log.info(
                    f'gait change to omega {omega:.4g} rad/s (hip period about '
                    f'{2.0 * math.pi / omega:.3f} s), {self._gait_words()}, over '
                    f'{self._gen.transition_time:g} s')
        if 'publish_rate' in changed:
            self._rate = changed['publish_rate']
            self._make_timer()
            log.info(f'publish_rate {self._rate:g} Hz')
        if 'joint_names' in changed:
            self._joint_names = list(changed['joint_names'])
            log.info(f'joint_names {self._joint_names}')
        if 'perturbation_enabled' in changed:
            self._perturbation_enabled = changed['perturbation_enabled']
            log.info(f'perturbation_enabled {self._perturbation_enabled}')
        if 'max_perturbation_position' in changed:
            self._max_position = changed['max_perturbation_position']
            log.info(f'max_perturbation_position {self._max_position:g} rad')
        if 'max_perturbation_velocity' in changed:
            self._max_velocity = changed['max_perturbation_velocity']
            log.info(f'max_perturbation_velocity {self._max_velocity:g} rad/s')

    # -- publishing ------------------------------------------------------------------------

    def _tick(self):
        """Advance the core to the clock's now and publish the references."""
        now = self.get_clock().now()
        now_ns = now.nanoseconds
        if now_ns == 0:
            return  # simulated time before the first /clock message
        gen = self._gen
        if self._t0_ns is None:
            self._t0_ns = now_ns - round(gen.t * 1e9)
        elapsed = (now_ns - self._t0_ns) * 1e-9
        if elapsed < gen.t:
            if gen.t - elapsed > 1e-6:
                self.get_logger().warning(
                    f'clock jumped back by {gen.t - elapsed:.6g} s: re-based, the gait '
                    'continues from where it was', throttle_duration_sec=THROTTLE_S)
            self._t0_ns = now_ns - round(gen.t * 1e9)
            elapsed = gen.t
        gen.advance_to(elapsed)
        self._ticks += 1
        if self._cmd_vel_enabled and now_ns - self._cmd_vel_ns > self._cmd_vel_timeout_ns \
                and not self._skill.speed_stands:
            self._speed_timed_out()
        if gen.recoveries != self._recoveries:
            self._recoveries = gen.recoveries
            self._trip_ns = now_ns
            self.get_logger().error(
                'the pattern generator left its bounds and was put back on the limit cycle '
                f'({gen.recoveries} times so far)', throttle_duration_sec=THROTTLE_S)
        position, velocity = self._skill.output_in('rad')
        if not all(math.isfinite(v) for v in position + velocity):
            self.get_logger().error(
                f'non-finite joint references {position} {velocity}: the pattern generator '
                'is reset to the limit cycle')
            gen.reset('limit-cycle')
            self._trip_ns = now_ns
            self._guard_resets += 1
            position, velocity = self._skill.output_in('rad')
        msg = JointState()
        msg.header.stamp = now.to_msg()
        msg.name = self._joint_names
        msg.position = position
        msg.velocity = velocity
        self._publisher.publish(msg)
        phase = self._phase_msg
        phase.data = gen.phase
        self._phase_publisher.publish(phase)

    # -- perturbations ---------------------------------------------------------------------

    def _throttled(self, kind):
        """
        Return None within THROTTLE_S of the last log line of ``kind``, else a suffix for it.

        The suffix (usually '') says how many lines were held back since the last one.
        rclpy's own ``throttle_duration_sec`` looks the caller up on the stack on every call
        (~0.4 ms): each perturbation message cost that much, and a flood of them starved the
        EventsExecutor's timer. This check costs a clock read.
        """
        now = time.monotonic()
        last, held = self._throttle.get(kind, (-math.inf, 0))
        if now - last < THROTTLE_S:
            self._throttle[kind] = (last, held + 1)
            return None
        self._throttle[kind] = (now, 0)
        return f' ({held} more since the last such line)' if held else ''

    def _on_perturbation(self, msg):
        """Apply a perturbation message whole, or refuse it whole."""
        if not self._perturbation_enabled:
            self._perturbations_refused += 1
            self._note_refusal()
            suffix = self._throttled('disabled')
            if suffix is not None:
                self.get_logger().warning(
                    f'perturbation refused: perturbation_enabled is false{suffix}')
            return
        try:
            kicks = parse_perturbation(msg.name, msg.position, msg.velocity,
                                       self._joint_names, self._max_position,
                                       self._max_velocity)
        except InputError as err:
            self._perturbations_refused += 1
            self._note_refusal()
            suffix = self._throttled('refused')
            if suffix is not None:
                self.get_logger().warning(f'perturbation refused: {err}{suffix}')
            return
        for index, dtheta, ddtheta in kicks:
            self._gen.perturb(self._network.names[index], dtheta, ddtheta, unit='rad')
        self._perturbations_applied += 1 if kicks else 0
        suffix = self._throttled('applied') if kicks else None
        if suffix is not None:
            words = ', '.join(f'{self._joint_names[i]} {p:+.4g} rad {v:+.4g} rad/s'
                              for i, p, v in kicks)
            self.get_logger().info(
                f'perturbation applied at t = {self._gen.t:.3f} s: {words}{suffix}')

    # -- walking skill: walk/stand, cmd_vel, gait phase, touchdowns, diagnostics -----------

    def _setup_skill(self, value):
        """Create the skill's service, topics and diagnostics timer (from the start values)."""
        self._ticks = 0
        self._trip_ns = None
        self._guard_resets = 0
        self._perturbations_applied = 0
        self._perturbations_refused = 0
        self._cmd_vel_enabled = value['cmd_vel_enabled']
        self._cmd_vel_timeout_ns = round(value['cmd_vel_timeout'] * 1e9)
        self._cmd_vel_ns = self.get_clock().now().nanoseconds
        self._diag_last = None  # (clock ns, tick count) of the last diagnostics
        self._phase_msg = Float64()
        self._phase_publisher = self.create_publisher(Float64, PHASE_TOPIC, QUEUE_DEPTH)
        self._diagnostics = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                  QUEUE_DEPTH)
        self._walk_service = self.create_service(SetBool, '~/walk', self._on_walk)
        self._cmd_vel = self.create_subscription(Twist, CMD_VEL_TOPIC, self._on_cmd_vel,
                                                 QUEUE_DEPTH)
        self._touchdowns = [
            self.create_subscription(Bool, topic, self._touchdown_callback(leg), QUEUE_DEPTH)
            for leg, topic in TOUCHDOWN_TOPICS.items()]
        self._diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        if not self._skill.walking:
            self.get_logger().info('standing (start_walking false): call ~/walk true to walk')

    def _apply_skill_parameters(self, changed):
        """Apply accepted changes of the skill's parameters (post-set callback)."""
        log = self.get_logger()
        if 'walk_ratio' in changed:
            self._skill.speed_policy = SpeedPolicy(walk_ratio=changed['walk_ratio'])
            log.info(f'walk_ratio {changed["walk_ratio"]:g}')
        if 'phase_reset_gain' in changed:
            self._skill.phase_reset.gain = changed['phase_reset_gain']
            log.info(f'phase_reset_gain {changed["phase_reset_gain"]:g}')
        if 'max_phase_reset' in changed:
            self._skill.phase_reset.max_step = changed['max_phase_reset']
            log.info(f'max_phase_reset {changed["max_phase_reset"]:g} rad')
        if 'cmd_vel_timeout' in changed:
            self._cmd_vel_timeout_ns = round(changed['cmd_vel_timeout'] * 1e9)
            log.info(f'cmd_vel_timeout {changed["cmd_vel_timeout"]:g} s')
        if 'cmd_vel_enabled' in changed and changed['cmd_vel_enabled'] != self._cmd_vel_enabled:
            self._cmd_vel_enabled = changed['cmd_vel_enabled']
            if self._cmd_vel_enabled:
                self._cmd_vel_ns = self.get_clock().now().nanoseconds
                log.info('cmd_vel_enabled true: the speed comes from cmd_vel (stands without '
                         'one for cmd_vel_timeout s)')
            else:
                words = self._skill.speed_commands_off()
                omega = self.get_parameter('omega').value
                amplitude = self.get_parameter('hip_amplitude').value
                self._gen.set_target(omega=omega, hip_amplitude=amplitude, unit='rad')
                log.info(f'cmd_vel_enabled false: back to omega {omega:.4g} rad/s, '
                         f'{self._gait_words(amplitude)} ({words})')

    def _note_refusal(self):
        """Count a refused change and note when (diagnostics WARN for RECENT_S)."""
        self._refusals += 1
        self._refusal_ns = self.get_clock().now().nanoseconds

    def _on_walk(self, request, response):
        """Service ~/walk: true walks, false stands; the message says what happened."""
        words = self._skill.walk(request.data)
        response.success = True
        response.message = words
        self.get_logger().info(f'~/walk {str(request.data).lower()}: {words}')
        return response

    def _on_cmd_vel(self, msg):
        """Take linear.x [m/s] as the walking speed (cmd_vel_enabled), 0 stands."""
        if not self._cmd_vel_enabled:
            suffix = self._throttled('cmd_vel off')
            if suffix is not None:
                self.get_logger().info(f'cmd_vel ignored: cmd_vel_enabled is false{suffix}')
            return
        v = msg.linear.x
        before = self._skill.speed_command
        try:
            used, words = self._skill.command_speed(v)
        except SpeedRefused as err:
            self._note_refusal()
            suffix = self._throttled('cmd_vel refused')
            if suffix is not None:
                self.get_logger().warning(f'cmd_vel refused: {err}{suffix}')
            return
        self._cmd_vel_ns = self.get_clock().now().nanoseconds
        if used != v:
            suffix = self._throttled('cmd_vel clamped')
            if suffix is not None:
                low, high = self._skill.speed_policy.reachable
                self.get_logger().warning(
                    f'cmd_vel {v:g} m/s is beyond the reachable {low:.4g} .. {high:.4g} m/s: '
                    f'clamped to {used:.4g} m/s{suffix}')
        if used != before and not words.startswith('already'):
            self.get_logger().info(f'cmd_vel {used:.4g} m/s: {words}')
        elif used != before:
            suffix = self._throttled('cmd_vel speed')
            if suffix is not None:
                omega, amplitude = self._gen.target
                self.get_logger().info(
                    f'cmd_vel {used:.4g} m/s: omega {omega:.4g} rad/s, '
                    f'{self._gait_words(amplitude / self._to_network)}{suffix}')

    def _speed_timed_out(self):
        words = self._skill.speed_timeout()
        self.get_logger().info(
            f'no cmd_vel for {self._cmd_vel_timeout_ns * 1e-9:g} s: {words}')

    def _touchdown_callback(self, leg):
        def callback(msg):
            self._on_touchdown(leg, msg.data)
        return callback

    def _on_touchdown(self, leg, loaded):
        """Take a leg's contact state; a false -> true edge moves the phase."""
        gen = self._gen
        if self._t0_ns is not None:  # reset at the time of the touchdown, not of the last tick
            elapsed = (self.get_clock().now().nanoseconds - self._t0_ns) * 1e-9
            if elapsed > gen.t:
                gen.advance_to(elapsed)
        shift = self._skill.contact(leg, bool(loaded))
        if shift is not None:
            suffix = self._throttled('touchdown')
            if suffix is not None:
                self.get_logger().info(
                    f'touchdown {leg}: phase moved by {shift:+.4f} rad{suffix}')

    def _publish_diagnostics(self):
        """Publish one DiagnosticStatus on /diagnostics: OK, WARN or ERROR, and the values."""
        now_ns = self.get_clock().now().nanoseconds
        last = self._diag_last
        self._diag_last = (now_ns, self._ticks)
        if last is None or now_ns <= last[0]:
            return
        rate = (self._ticks - last[1]) / ((now_ns - last[0]) * 1e-9)
        recent = round(RECENT_S * 1e9)
        skill = self._skill
        status = DiagnosticStatus(name=self.get_fully_qualified_name(), hardware_id='')
        reasons = []
        if self._trip_ns is not None and now_ns - self._trip_ns <= recent:
            status.level = DiagnosticStatus.ERROR
            reasons.append(f'bounds guard tripped in the last {RECENT_S:g} s')
        if rate < RATE_WARN_FRACTION * self._rate:
            reasons.append(f'publishing at {rate:.1f} Hz of {self._rate:g} Hz')
        if self._refusal_ns is not None and now_ns - self._refusal_ns <= recent:
            reasons.append(f'a change was refused in the last {RECENT_S:g} s')
        if not reasons:
            status.level = DiagnosticStatus.OK
        elif status.level != DiagnosticStatus.ERROR:
            status.level = DiagnosticStatus.WARN
        status.message = '; '.join(reasons) or ('walking' if skill.walking else 'standing')
        if skill.in_transition:
            state = 'starting' if skill.walking else 'stopping'
        else:
            state = 'walking' if skill.walking else 'standing'
        reset = skill.phase_reset
        values = (
            ('achieved_rate_hz', f'{rate:.2f}'), ('publish_rate_hz', f'{self._rate:g}'),
            ('omega_rad_s', f'{self._gen.omega:.6g}'),
            ('hip_amplitude_rad', f'{self._gen.hip_amplitude / self._to_network:.6g}'),
            ('state', state), ('transition', str(skill.in_transition).lower()),
            ('phase_rad', f'{skill.phase:.6f}'),
            ('speed_command_m_s', '' if skill.speed_command is None
             else f'{skill.speed_command:.6g}'),
            ('perturbations_applied', str(self._perturbations_applied)),
            ('perturbations_refused', str(self._perturbations_refused)),
            ('changes_refused', str(self._refusals)),
            ('touchdowns_used', str(reset.used)), ('touchdowns_ignored', str(reset.ignored)),
            ('guard_trips', str(self._gen.recoveries + self._guard_resets)))
        status.values = [KeyValue(key=k, value=v) for k, v in values]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics.publish(array)


def _parse_options(argv):
    parser = argparse.ArgumentParser(
        prog=NODE_NAME, description='Publish hip and knee joint references of the coupled '
        'Rayleigh oscillator pattern generator (ROS arguments go after --ros-args).')
    parser.add_argument('--executor', choices=EXECUTORS, default='single',
                        help="'single' (SingleThreadedExecutor, default) or 'events' "
                        '(rclpy.experimental.EventsExecutor)')
    return parser.parse_args(remove_ros_args(argv)[1:])


class _Stop:
    """The stop signals (SIGINT, SIGTERM) that :func:`main` has received."""

    received = []

    @classmethod
    def handler(cls, signum, frame):
        cls.received.append(signum)


def main(args=None):
    """
    Run the node until SIGINT or SIGTERM; return the exit code (0, 1 at a bad start, 2).

    A signal at any moment from here on ends the node with 0 and no traceback. Both signals
    are only noted (by ``_Stop``, whose handler rclpy also calls once ``rclpy.init`` has
    installed its own, which shut the context down and wake the executor): the node is not
    created after one, and the spin loop ends on one. Nothing raises KeyboardInterrupt: one
    raised by a signal handler lands wherever the main thread is, which may be a weakref
    callback or a ``__del__`` that swallows it (seen: a node that then ignored the signal) or
    a half-made rclpy ``Task``. A SIGTERM before ``rclpy.init`` no longer kills the process
    (exit -15). An error of a node being created or a message being published on the context
    a signal has just shut down (``RCLError``) is the shutdown, not a failure.
    """
    _Stop.received.clear()
    if threading.current_thread() is threading.main_thread():
        for stop in (signal.SIGINT, signal.SIGTERM):
            signal.signal(stop, _Stop.handler)
    node = None
    code = 0
    try:
        argv = list(sys.argv if args is None else args)
        try:
            options = _parse_options(argv)
            rclpy.init(args=argv)
        except Exception as err:  # noqa: B902 - rclpy's RCLInvalidROSArgsError and the like
            print(f'[ERROR] [{NODE_NAME}]: invalid arguments: {err}', file=sys.stderr)
            return 2
        if not _Stop.received:
            if options.executor == 'events':
                from rclpy.experimental import EventsExecutor
                executor = EventsExecutor()
            else:
                executor = SingleThreadedExecutor()
            node = CpgNode()
            executor.add_node(node)
            node.start()
            # EventsExecutor.spin() is unreliable here (platform notes): poll spin_once.
            timeout = 0.1 if options.executor == 'events' else None
            while rclpy.ok() and not _Stop.received:
                executor.spin_once(timeout_sec=timeout)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError as err:
        get_logger(NODE_NAME).error(str(err))
        code = 1
    except Exception:  # noqa: B902 - see the docstring
        if rclpy.ok() and not _Stop.received:
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())

"""
The diagnostics of ``cpg_node``: one ``DiagnosticStatus`` a second on ``/diagnostics``.

The level and its reasons are :func:`cpg_gait.robot.diagnostics.gait_status`'s (the achieved
rate, a stalled clock, a recent refusal, a recent guard trip), and the WARN reasons of the
node's ports (the feedback's stale inputs and refused samples); the values are the gait, the
skill's state, the node's counts and the ports' own. Published on the steady clock (a stopped
/clock is reported, not silent).
"""

from cpg_gait.robot.diagnostics import gait_status
from cpg_gait.robot.diagnostics import worse
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from cpg_gait.ros.port import QUEUE_DEPTH
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue
from rclpy.clock import Clock
from rclpy.clock_type import ClockType

DIAGNOSTICS_TOPIC = '/diagnostics'
#: Period [s] of /diagnostics.
DIAGNOSTICS_PERIOD = 1.0


class DiagnosticsPort(Port):
    """
    Publish the node's status on /diagnostics every DIAGNOSTICS_PERIOD of the steady clock.

    On the steady clock, so that a /clock that stops (or never starts) is reported, not
    silent: the rate is the ticks over the gait's own time in the period, and a period in
    which the gait's time did not move is a stalled clock (WARN). The gait's time never goes
    back, so a refusal or a guard trip stays recent for RECENT_S of it whatever /clock does.
    """

    def __init__(self, node):
        super().__init__(node)
        self._last = None  # (gait time [s], tick count) of the last diagnostics
        self._stalled_since = None  # steady ns from which the gait's time has not moved
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                QUEUE_DEPTH)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = node.create_timer(DIAGNOSTICS_PERIOD, self._publish, clock=self._steady)

    def pause(self):
        """Stop publishing (a managed node while inactive)."""
        self._timer.cancel()

    def resume(self):
        """Publish again, the achieved rate measured afresh."""
        self._last = None
        self._timer.reset()

    @locked
    def _publish(self):
        """Publish one DiagnosticStatus on /diagnostics: OK, WARN or ERROR, and the values."""
        node = self._node
        gen = node._gen
        steady_ns = self._steady.now().nanoseconds
        t = gen.t
        last = self._last
        self._last = (t, node._ticks)
        if last is None:
            self._stalled_since = steady_ns
            return
        if t > last[0]:
            rate = (node._ticks - last[1]) / (t - last[0])
            self._stalled_since = None
        else:
            rate = 0.0
            if self._stalled_since is None:
                self._stalled_since = steady_ns - round(DIAGNOSTICS_PERIOD * 1e9)
        stalled = (None if self._stalled_since is None
                   else (steady_ns - self._stalled_since) * 1e-9)
        level, reasons = gait_status(
            rate, node._rate,
            None if node._refusal_t is None else t - node._refusal_t,
            None if node._trip_t is None else t - node._trip_t, stalled)
        # the ports' own warnings (the feedback's stale inputs), values after the node's
        extra = [port.status() for port in node.ports]
        warn = [reason for port_warn, _ in extra for reason in port_warn]
        level = worse(level, 'WARN') if warn else level
        reasons = list(reasons) + warn
        skill = node._skill
        status = DiagnosticStatus(name=node.get_fully_qualified_name(), hardware_id='',
                                  level=getattr(DiagnosticStatus, level))
        status.message = '; '.join(reasons) or ('walking' if skill.walking else 'standing')
        status.values = [KeyValue(key=k, value=v) for k, v in self._values(rate)] + [
            KeyValue(key=k, value=v) for _, values in extra for k, v in values]
        array = DiagnosticArray(status=[status])
        array.header.stamp = node.get_clock().now().to_msg()
        self._publisher.publish(array)

    def _values(self, rate):
        """Return the status's ``(key, value)`` pairs, at the achieved ``rate`` [Hz]."""
        node = self._node
        skill, gen, perturbations = node._skill, node._gen, node._perturbation
        if skill.in_transition:
            state = 'starting' if skill.walking else 'stopping'
        else:
            state = 'walking' if skill.walking else 'standing'
        reset = skill.phase_reset
        return (
            ('achieved_rate_hz', f'{rate:.2f}'), ('publish_rate_hz', f'{node._rate:g}'),
            ('omega_rad_s', f'{gen.omega:.6g}'),
            ('hip_amplitude_rad', f'{gen.hip_amplitude * node._to_rad:.6g}'),
            ('state', state), ('transition', str(skill.in_transition).lower()),
            ('phase_rad', f'{skill.phase:.6f}'),
            ('speed_command_m_s', '' if skill.speed_command is None
             else f'{skill.speed_command:.6g}'),
            ('perturbations_applied', str(perturbations.applied)),
            ('perturbations_refused', str(perturbations.refused)),
            ('changes_refused', str(node._refusals)),
            ('touchdowns_used', str(reset.used)), ('touchdowns_ignored', str(reset.ignored)),
            ('guard_trips', str(gen.recoveries + node._guard_resets)),
            ('clock_back_and_forth', str(node._clock_watch.back_and_forth)))

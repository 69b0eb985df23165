"""
The diagnostics of ``cpg_node``: one ``DiagnosticStatus`` a second on ``/diagnostics``.

The level and its reasons are :func:`cpg_gait.robot.diagnostics.gait_status`'s (the achieved
rate, a recent refusal, a recent guard trip), and the WARN reasons of the node's ports (the
feedback's stale inputs and refused samples); the values are the gait, the skill's state, the
node's counts and the ports' own.
"""

from cpg_gait.robot.diagnostics import gait_status
from cpg_gait.robot.diagnostics import worse
from cpg_gait.ros.port import locked
from cpg_gait.ros.port import Port
from cpg_gait.ros.port import QUEUE_DEPTH
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from diagnostic_msgs.msg import KeyValue

DIAGNOSTICS_TOPIC = '/diagnostics'
#: Period [s] of /diagnostics.
DIAGNOSTICS_PERIOD = 1.0


class DiagnosticsPort(Port):
    """Publish the node's status on /diagnostics every DIAGNOSTICS_PERIOD (node clock)."""

    def __init__(self, node):
        super().__init__(node)
        self._last = None  # (clock ns, tick count) of the last diagnostics
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                QUEUE_DEPTH)
        self._timer = node.create_timer(DIAGNOSTICS_PERIOD, self._publish)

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
        now_ns = node.get_clock().now().nanoseconds
        last = self._last
        self._last = (now_ns, node._ticks)
        if last is None or now_ns <= last[0]:
            return
        rate = (node._ticks - last[1]) / ((now_ns - last[0]) * 1e-9)
        level, reasons = gait_status(
            rate, node._rate,
            None if node._refusal_ns is None else (now_ns - node._refusal_ns) * 1e-9,
            None if node._trip_ns is None else (now_ns - node._trip_ns) * 1e-9)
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
            ('guard_trips', str(gen.recoveries + node._guard_resets)))

"""
Answers to service clients that went away are not sent: sending them stalls the whole process.

rmw_fastrtps waits up to 100 ms in ``rmw_send_response`` for a client's response reader that is
gone, and rclpy holds the GIL through the call: every answer owed to a vanished client froze the
executor and the publishing thread alike. A client that sent 20 ``~/walk`` requests and exited
without reading the answers, five times over, took ``cpg_node`` from 100 to 21–41 Hz (10–12 Hz
with ``get_parameters``), with one "failed to send response (timeout)" from rclpy.

:func:`guard_responses` wraps ``send_response`` of every service of a node (its own and
rclpy's parameter services): an answer is sent only while the graph shows a client of the
service; otherwise it is dropped and counted, and a throttled WARN says so. The graph names
no client of a request (rclpy's request header has only its sequence number): while another
client of the same service stays, an answer to one that went away is still sent, and stalls.
"""

import math
import time

#: Minimum interval [s] between two WARN lines about dropped answers.
THROTTLE_S = 1.0


class ResponseGuard:
    """The wrapped services of one node and the answers it dropped (:attr:`dropped`)."""

    def __init__(self, node):
        self._node = node
        self.dropped = 0
        self._last_warning = -math.inf
        self._held = 0

    def wrap_all(self):
        """Wrap every service the node has now (call again after creating more)."""
        for service in list(self._node.services):
            # marked on the service itself: a managed node destroys and makes services again
            # (an id may come back), and a second wrap would ask the graph twice
            if not getattr(service, '_cpg_guarded', False):
                service._cpg_guarded = True
                service.send_response = self._guarded(service, service.send_response)

    def _guarded(self, service, send):
        name = service.srv_name

        def send_response(response, header):
            if self._node.count_clients(name) == 0:
                self._drop(name)
                return None
            return send(response, header)
        return send_response

    def _drop(self, name):
        self.dropped += 1
        now = time.monotonic()
        if now - self._last_warning < THROTTLE_S:
            self._held += 1
            return
        held, self._held = self._held, 0
        self._last_warning = now
        more = f' ({held} more since the last such line)' if held else ''
        self._node.get_logger().warning(
            f'a client of {name} went away before its answer: not sent (sending it would '
            f'stall the gait){more}')


def guard_responses(node):
    """Wrap every service of ``node`` (see the module docstring); return the guard."""
    guard = ResponseGuard(node)
    guard.wrap_all()
    return guard

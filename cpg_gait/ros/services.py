"""
Answers to service clients that went away are not sent: sending them stalls the whole process.

rmw_fastrtps waits up to 100 ms in ``rmw_send_response`` for a client's response reader that is
gone, and rclpy holds the GIL through the call: every answer owed to a vanished client froze the
executor and the publishing thread alike. A client that sent 20 ``~/walk`` requests and exited
without reading the answers, five times over, took ``cpg_node`` from 100 to 21–41 Hz (10–12 Hz
with ``get_parameters``), with one "failed to send response (timeout)" from rclpy.

:func:`guard_responses` wraps ``send_response`` of every service of a node (its own and
rclpy's parameter services): an answer is sent only while the graph shows a client of the
service. Otherwise it waits, for up to :data:`GRACE_S`: the ROS graph may learn of a new
client after its first request arrives (answers to fresh clients were lost so). It is sent as
soon as the graph shows a client, or dropped and counted after the grace, with a throttled
WARN. The graph names no client of a request (rclpy's request header has only its sequence
number): while another client of the same service stays, or while the graph still shows a
client whose reader is gone, an answer to it is still sent, and stalls.
"""

import math
import threading
import time

from rclpy.clock import Clock
from rclpy.clock_type import ClockType

#: Minimum interval [s] between two WARN lines about dropped answers.
THROTTLE_S = 1.0
#: How long [s] an answer waits for the graph to show a client of its service: longer than
#: the graph's lag behind a new client's first request (milliseconds here), shorter than a
#: new process takes to come up with a client (a new client of the service shown in the
#: grace gets the answers waiting, and those owed to a vanished one stall again).
GRACE_S = 0.25
#: Interval [s] of the looks at the graph while answers wait.
RETRY_S = 0.01
#: Most answers waiting at once (a flood of requests from vanishing clients stays bounded).
MAX_WAITING = 1000


class ResponseGuard:
    """The wrapped services of one node and the answers it dropped (:attr:`dropped`)."""

    def __init__(self, node):
        self._node = node
        self.dropped = 0
        self._last_warning = -math.inf
        self._held = 0
        self._waiting = []  # (deadline [s, monotonic], name, send, response, header)
        self._lock = threading.Lock()  # an executor with threads may answer in several
        # on the steady clock (a stopped /clock must not keep answers waiting), idle until
        # an answer waits
        self._timer = node.create_timer(RETRY_S, self._retry,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME),
                                        autostart=False)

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
            if self._node.count_clients(name) > 0:
                return send(response, header)
            with self._lock:
                if len(self._waiting) >= MAX_WAITING:
                    self._drop(name)
                    return None
                self._waiting.append((time.monotonic() + GRACE_S, name, send, response,
                                      header))
                if self._timer.is_canceled():
                    self._timer.reset()
            return None
        return send_response

    def _retry(self):
        """Send the waiting answers whose service the graph now shows a client of."""
        now = time.monotonic()
        with self._lock:
            waiting, self._waiting = self._waiting, []
            if not waiting:
                self._timer.cancel()
        keep = []
        for item in waiting:
            deadline, name, send, response, header = item
            if self._node.count_clients(name) > 0:
                send(response, header)
            elif now > deadline:
                with self._lock:
                    self._drop(name)
            else:
                keep.append(item)
        with self._lock:
            self._waiting = keep + self._waiting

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

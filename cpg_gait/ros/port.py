"""
What the parts of ``cpg_node`` share: the port interface, the lock decorator, the throttle.

:class:`~cpg_gait.ros.node.CpgNode` is a composition of ports, each one interface of the node
(its parameters, the perturbation input, the skill's services and topics, the robot outputs,
diagnostics, the single-instance check) in its own module. A port is made with the node and
the start-up parameter values, creates its own publishers, subscriptions, services and timers
on the node, and takes part in the node's life through :class:`Port`'s small interface. A new
interface (e.g. the sensory feedback inputs ``joint_states``, ``imu``, ``odom``) is one more
port: a module with a :class:`Port` subclass, added to the list in ``CpgNode._setup``.
"""

import functools
import math
import time

#: Depth of the node's publishers and subscriptions (but the perturbation's).
QUEUE_DEPTH = 10
#: Minimum interval [s] between two log lines of the same kind (a refusal, a change).
THROTTLE_S = 1.0


class StartupError(Exception):
    """The node cannot start; the message is the one line to log."""


def locked(method):
    """
    Run a callback of the executor with the node's lock: the ticker thread shares the core.

    The decorated method's object has ``_lock``: the node's own lock (a port keeps the
    node's). Every executor callback that reads or changes the generator, the skill or the
    robot outputs is decorated so.
    """
    @functools.wraps(method)
    def with_lock(self, *args, **kwargs):
        with self._lock:
            return method(self, *args, **kwargs)
    return with_lock


class Throttle:
    """
    Log lines of one kind at most once per THROTTLE_S, and count the ones held back.

    rclpy's own ``throttle_duration_sec`` looks the caller up on the stack on every call
    (~0.4 ms): each perturbation message cost that much, and a flood of them starved the
    EventsExecutor's timer. This check costs a clock read.
    """

    def __init__(self):
        self._last = {}  # kind of log line -> (time of the last one, lines held back)

    def __call__(self, kind):
        """Return None within THROTTLE_S of the last line of ``kind``, else a suffix for it."""
        now = time.monotonic()
        last, held = self._last.get(kind, (-math.inf, 0))
        if now - last < THROTTLE_S:
            self._last[kind] = (last, held + 1)
            return None
        self._last[kind] = (now, 0)
        return f' ({held} more since the last such line)' if held else ''


class Port:
    """
    One interface of the node: made with it, told of parameter changes, started with it.

    Subclasses keep the node (``self._node``) and its lock (``self._lock``, for
    :func:`locked` callbacks) and override what they need of the hooks below.
    """

    def __init__(self, node):
        self._node = node
        self._lock = node._lock

    def apply_parameters(self, changed):
        """Apply accepted changes ``{name: value}`` of parameters (post-set, with the lock)."""

    def start(self):
        """Begin (called by ``CpgNode.start``, once the node is in its executor)."""

    def stop(self):
        """End what :meth:`start` began (the node stops publishing or is destroyed)."""

    def status(self):
        """Return (WARN reasons, ``(key, value)`` pairs) this port adds to /diagnostics."""
        return (), ()

    def info_change(self, kind, text):
        """Log the change of ``kind`` at INFO, throttled per kind (THROTTLE_S)."""
        suffix = self._node._throttled(f'set {kind}')
        if suffix is not None:
            self._node.get_logger().info(text + suffix)

"""
The single-instance check of ``cpg_node`` and ``walker_sim``: one node per fully-qualified name.

Two nodes of one name on one topic would drive one robot with two gaits (two ``walker_sim``:
two simulations on one ``/clock``). Each node publishes, on a hidden private topic, its start
time (:data:`START_TOKEN`); for DUPLICATE_WINDOW_S after its start a node looks for another of
its name and stops if that one was there first.
"""

import time

from cpg_gait.ros.port import Port
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from sensor_msgs.msg import JointState

#: For how long [s] after its start a node looks for another of its fully-qualified name.
DUPLICATE_WINDOW_S = 2.0
#: Interval [s] of those looks.
DUPLICATE_POLL_S = 0.1
#: How long [s] another node of the name may show no start time before it counts as first.
TOKENLESS_S = 1.0
#: Hidden private topic whose name ends in the node's start time [ns since the epoch]: tells
#: another node of the same name which of the two was there first.
START_TOKEN = '_started_'


class SingleInstance(Port):
    """
    Stop the node (``node.failure``) if another of its name was in the graph first.

    Made first of all, so that another node of this name sees the start time with the name;
    looks from :meth:`start` on.
    """

    def __init__(self, node, on_duplicate=None, what=None):
        # a port of cpg_node, or the same check for another node (walker_sim): no lock needed
        self._node = node
        self._lock = getattr(node, '_lock', None)
        #: ``on_duplicate(reason)`` stops the node; cpg_node's default stops its ticker.
        self._on_duplicate = on_duplicate
        #: What two nodes of the name would do, in words (for the reason).
        self._what = what
        self._started_ns = time.time_ns()
        self._token = node.create_publisher(JointState, f'~/{START_TOKEN}{self._started_ns}', 1)
        self._timer = None
        self._deadline = None
        self._tokenless_since = None

    def start(self):
        """Look for another node of this name, in the background for DUPLICATE_WINDOW_S."""
        self._deadline = time.monotonic() + DUPLICATE_WINDOW_S
        self._tokenless_since = None
        # On the steady clock: the ROS clock may be a simulated one that does not run yet.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self._node.create_timer(DUPLICATE_POLL_S, self._look, clock=steady)

    def _look(self):
        """
        Stop the node if another of its name was in the graph first (one look).

        A node that sees another of its name in the graph stops if that one started first, or
        if that one shows no start time for TOKENLESS_S (it is not a cpg_node; a cpg_node just
        made shows its start time a moment after its name). A node whose window has ended
        never stops for a newcomer: the one that was there first goes on undisturbed.
        """
        node = self._node
        me = (node.get_name(), node.get_namespace())
        count = node.get_node_names_and_namespaces().count(me)
        now = time.monotonic()
        if count > 1:
            prefix = f'{node.get_fully_qualified_name()}/{START_TOKEN}'
            others = [int(name[len(prefix):]) for name, _ in node.get_topic_names_and_types()
                      if name.startswith(prefix) and name[len(prefix):].isdigit()
                      and int(name[len(prefix):]) != self._started_ns]
            first = [t for t in others if t <= self._started_ns]
            # A node just made is in the graph a little before its start time is.
            tokenless = len(others) < count - 1
            if tokenless and self._tokenless_since is None:
                self._tokenless_since = now
            if first or (tokenless and now - self._tokenless_since >= TOKENLESS_S):
                since = (f'started {(self._started_ns - min(first)) * 1e-9:.3f} s before '
                         'this one' if first else 'it shows no start time: taken for the first')
                what = self._what or ('two pattern generators would publish on '
                                      f'{node._publisher.topic_name}')
                self._stop_for(
                    f'another node named {node.get_fully_qualified_name()} is running '
                    f'({since}): {what}; this one exits')
                return
            if tokenless:
                return  # looking on, past the window if need be
        self._tokenless_since = None
        if now >= self._deadline:
            self._stop_looking()

    def _stop_for(self, reason):
        """Stop publishing and looking; ``main`` logs ``reason`` and exits with 1."""
        self._stop_looking()
        if self._on_duplicate is not None:
            self._on_duplicate(reason)
            return
        self._node.failure = reason
        self._node._ticker.stop()

    def _stop_looking(self):
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
        self._timer = None

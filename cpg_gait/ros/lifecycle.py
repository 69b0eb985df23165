"""
``cpg_node --lifecycle``: the same node as a managed (lifecycle) node.

:class:`CpgLifecycleNode` is :class:`~cpg_gait.ros.node.CpgNode` with rclpy's lifecycle state
machine (``LifecycleNodeMixin``: the services ``~/get_state``, ``~/change_state``,
``~/get_available_states``, ``~/get_available_transitions``, ``~/get_transition_graph``):

* **unconfigured** (at start): the parameters are declared and can be set (each checked on
  its own); no network, no output topic, nothing published.
* **configure**: loads the network and the robot map from the parameters and checks the
  start-up gait, exactly as the plain node does at start; a refusal fails the transition
  (back to unconfigured) with the reason in the log. Success makes the topics, the services
  and the subscriptions: **inactive**, still silent.
* **activate**: starts the ticker (``joint_references``, ``gait_phase``, the robot's outputs)
  and ``/diagnostics``; the gait walks if ``start_walking`` (after a deactivation it blends
  from the standing posture into the gait).
* **deactivate**: stands smoothly (the walk/stand blend of ``~/walk false``), waits until the
  output is the standing posture at rest, then stops publishing.
* **cleanup**: destroys what configure made (back to unconfigured); **shutdown** (from any
  state) stops and destroys it all (finalized). SIGINT or SIGTERM exits 0 in any state.

The node spins on a single-threaded executor, as the plain node does. A deactivate asked over
``~/change_state`` stands before rclpy's state machine is called, in a coroutine that gives
the executor back at every look (:meth:`CpgLifecycleNode._change_state`), so that ``/clock``
(with ``use_sim_time``) and every other callback keep being served while the stand runs. A
thread of the executor held for the stand would stop the simulated clock the stand runs on;
rclpy's ``MultiThreadedExecutor``, which would keep one thread free, busy-waits while a
callback group is taken and published at 1.6-22.6 Hz of 100 (bench/bench_sim_clock.py).
"""

import threading
import time

from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.posture import blend_duration
from cpg_gait.ros.node import CpgNode
from cpg_gait.ros.port import StartupError
from lifecycle_msgs.msg import Transition
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.lifecycle import LifecycleNodeMixin
from rclpy.lifecycle import TransitionCallbackReturn

#: Longest wait [s of wall time] for the stand of a deactivation, as a multiple of the blend
#: and a floor: a simulated clock that stops leaves the node standing still, not hung.
STAND_WAIT_FACTOR = 4.0
STAND_WAIT_MIN_S = 10.0
#: Interval [s] of the looks at the stand of a deactivation not asked over the service
#: (``trigger_deactivate``), which holds its thread.
STAND_POLL_S = 0.005


class _NextRound:
    """Awaited in an executor's coroutine: resumed at the executor's next round."""

    def __await__(self):
        yield


def _entities(node):
    """Return the ids of every publisher, subscription, service, client and timer of ``node``."""
    return {id(e) for kind in ('publishers', 'subscriptions', 'services', 'clients', 'timers')
            for e in getattr(node, kind)}


class CpgLifecycleNode(LifecycleNodeMixin, CpgNode):
    """The pattern generator as a managed node (see the module docstring)."""

    def __init__(self, **kwargs):
        self._stopping = threading.Event()
        CpgNode.__init__(self, **kwargs)
        self._unconfigured_entities = _entities(self)
        LifecycleNodeMixin.__init__(self, callback_group=MutuallyExclusiveCallbackGroup())
        self._unconfigured_entities |= _entities(self)
        self._stood = False  # the stand of the deactivation asked for is done
        change = self._service_change_state  # rclpy's (LifecycleNodeMixin)
        self._answer_change, change.callback = change.callback, self._change_state
        self.responses.wrap_all()  # the lifecycle services too (cpg_gait.ros.services)
        self.get_logger().info('unconfigured: configure loads the network and the robot map')

    def _setup(self):
        """Declare the parameters only: configure does the rest."""
        self._configured = False
        self._declare()

    def start(self):
        """Do nothing: activate starts publishing (the plain node's :meth:`start`)."""

    def stop(self):
        """Stop waiting and publishing (the process is ending)."""
        self._stopping.set()

    # -- transitions -----------------------------------------------------------------------

    def on_configure(self, state):
        """Load the network and the map, check the gait; FAILURE (logged) on a refusal."""
        with self._lock:
            self._t0_ns = self._last_tick_ns = self._stale_ns = None
            self._recoveries = 0
            value = {spec.name: self.get_parameter(spec.name).value for spec in PARAMETERS}
            try:
                self._configure(value)
            except StartupError as err:
                self.get_logger().error(f'configure refused: {err}')
                self._destroy_configured()
                return TransitionCallbackReturn.FAILURE
            self._diagnostics.pause()  # while active only
            self._configured = True
        self.get_logger().info('configured (inactive): activate publishes')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        """Start the ticker and the diagnostics; walk if ``start_walking``."""
        with self._lock:
            self._t0_ns = self._last_tick_ns = None  # the gait goes on from where it stood
            if self.get_parameter('start_walking').value and not self._skill.walking:
                self.get_logger().info(f'walking: {self._skill.walk(True)}')
            self._diagnostics.resume()
        CpgNode.start(self)
        self.get_logger().info('active: publishing')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state):
        """Stand smoothly, wait for the standing posture at rest, stop publishing."""
        if not self._stood:  # not asked over ~/change_state (trigger_deactivate)
            for _ in self._stand():
                self._stopping.wait(STAND_POLL_S)
        self._stood = False
        self._stop_publishing()
        self.get_logger().info('inactive: standing, not publishing')
        return TransitionCallbackReturn.SUCCESS

    async def _change_state(self, request, response):
        """Answer ``~/change_state``: a deactivation stands first, the executor spinning on."""
        if self._deactivates(request.transition):
            for _ in self._stand():
                await _NextRound()
            self._stood = True
        return self._answer_change(request, response)

    def _deactivates(self, transition):
        """Return True if ``transition`` is a deactivation and the node is active."""
        asked = transition.label == 'deactivate' if transition.label else \
            transition.id == Transition.TRANSITION_DEACTIVATE
        return asked and self._state_machine.current_state[1] == 'active'

    def _stand(self):
        """Begin the stand; yield while it runs, until its wall-clock bound."""
        with self._lock:
            words = self._skill.walk(False)
            wait = max(STAND_WAIT_MIN_S, STAND_WAIT_FACTOR * blend_duration(
                self._gen.transition_time, self._gen.omega))
        self.get_logger().info(f'deactivating: {words}')
        deadline = time.monotonic() + wait
        while self._skill.in_transition and self.context.ok() \
                and not self._stopping.is_set() and self.ticker_error is None:
            if time.monotonic() > deadline:
                self.get_logger().warning(
                    f'the stand did not end within {wait:g} s (is the clock running?): '
                    'stopping where it is')
                return
            yield

    def on_cleanup(self, state):
        """Destroy what configure made: back to unconfigured."""
        self._stop_publishing()
        with self._lock:
            self._destroy_configured()
        self.get_logger().info('cleaned up (unconfigured)')
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        """Stop and destroy everything but the lifecycle services (finalized)."""
        self._stop_publishing()
        with self._lock:
            self._destroy_configured()
        self.get_logger().info('shut down (finalized)')
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        """Stop and destroy what was made; go back to unconfigured."""
        return self.on_cleanup(state)

    # -- helpers ---------------------------------------------------------------------------

    def _stop_publishing(self):
        if self._ticker is not None:
            self._ticker.stop()
            self._ticker = None
        for port in self.ports:
            port.stop()  # the look-ahead's thread, before its publisher may go
        self._single_instance._stop_looking()
        if self._configured:
            self._diagnostics.pause()

    def _destroy_configured(self):
        """Destroy every entity made since the node was unconfigured; forget the core."""
        for kind, destroy in (('publishers', self.destroy_publisher),
                              ('subscriptions', self.destroy_subscription),
                              ('services', self.destroy_service),
                              ('clients', self.destroy_client),
                              ('timers', self.destroy_timer)):
            for entity in list(getattr(self, kind)):
                if id(entity) not in self._unconfigured_entities:
                    destroy(entity)
        self._gen = None
        self._robot = None
        self._feedback_port = None
        self.ports = [self._single_instance, self._parameter_port]
        self._configured = False

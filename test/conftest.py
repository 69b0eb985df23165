"""
Shared set-up of the tests: an isolated DDS domain, a probe node, node processes.

At import (before any rclpy context exists) the session gets

* its own ``ROS_DOMAIN_ID`` in 1 … 200, held by a lock file as long as the process runs, so
  that concurrent test runs on this machine never see each other's topics (one derived from
  the process id alone was shared by two suites side by side: each saw the other's
  ``walker_sim`` and diagnostics);
* ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (traffic stays on loopback);
* ``FASTRTPS_DEFAULT_PROFILES_FILE`` = ``config/fastdds_fast_discovery.xml`` (fast initial
  participant announcements) unless already set;
* ``ROS_LOG_DIR`` = a temporary directory unless already set.

Fixtures: ``ros`` (session) is a :class:`RosHarness`: an rclpy context with a probe node
spinning in a background thread, with helpers to record topics, wait for events and call
parameter services. ``launch_node`` / ``launch_node_class`` start the ``cpg_node`` console
script as real processes and stop them with SIGINT at teardown, asserting a clean exit.
"""

import atexit
import fcntl
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from cpg_gait.ros.stacks import STACKS_SIGNAL
import pytest

TEST_DIR = Path(__file__).resolve().parent
PACKAGE_ROOT = TEST_DIR.parent
CPG_NODE = Path(sys.executable).parent / 'cpg_node'

#: The executables that print their threads' stacks on STACKS_SIGNAL (cpg_gait.ros.stacks).
STACK_EXECUTABLES = ('cpg_node', 'walker_sim')

#: Default timeout [s] of every wait on a ROS event; a miss fails the test loudly.
TIMEOUT = 15.0

#: How long [s] an idempotent request waits for its answer before it is sent again
#: (RosHarness.answered); not a bound on the answer, which may take up to its timeout.
RESEND_S = 1.0

#: Lock files of the domain this process holds (open until it ends).
_DOMAIN_LOCKS = []


def _own_domain():
    """Return a ROS domain (1-200) that no other process holds: the first free from the pid's."""
    first = os.getpid() % 200
    for k in range(200):
        domain = 1 + (first + k) % 200
        lock = open(Path(tempfile.gettempdir()) / f'cpg_gait_ros_domain_{domain}.lock', 'w')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        _DOMAIN_LOCKS.append(lock)
        return domain
    raise RuntimeError('every ROS domain in 1 … 200 is held by another test process')


os.environ['ROS_DOMAIN_ID'] = str(_own_domain())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE',
                      str(TEST_DIR.parent / 'config' / 'fastdds_fast_discovery.xml'))
if not os.environ.get('ROS_LOG_DIR'):
    _LOG_DIR = tempfile.mkdtemp(prefix='cpg_gait_ros_log_')
    os.environ['ROS_LOG_DIR'] = _LOG_DIR
    atexit.register(shutil.rmtree, _LOG_DIR, ignore_errors=True)


def wait_until(predicate, timeout=TIMEOUT, what='the condition', poll=0.005):
    """
    Poll ``predicate`` until it is true; fail the test after ``timeout`` seconds.

    ``what`` may be a callable: it is called at the failure, so that what it reports (a
    node's log, the last message received) is what the test had when it gave up.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout:g} s waiting for '
                        f'{what() if callable(what) else what}')
        time.sleep(poll)


def log_time(stderr, words, last=False):
    """
    Return the node-clock time [s] of the first log line of ``stderr`` that holds ``words``.

    With ``last``, of the last such line. rclpy stamps each line
    ``[LEVEL] [sec.nanosec] [name]: message`` when the node logs it: a time on the node's own
    clock, as its messages' stamps are, however late the test process reads either.
    """
    lines = stderr.splitlines()
    for line in reversed(lines) if last else lines:
        if words in line:
            match = re.match(r'\[\w+\] \[(\d+\.\d+)\]', line)
            assert match, f'a log line without a time: {line!r}'
            return float(match[1])
    raise AssertionError(f'no log line with {words!r}')


class Diagnostics:
    """The node's statuses on /diagnostics, by fully qualified node name."""

    def __init__(self, ros, name):
        from diagnostic_msgs.msg import DiagnosticArray
        self.name = name
        self.recorder = ros.recorder('/diagnostics', DiagnosticArray, depth=100)

    def counts(self, keys, since=None):
        """Wait for a status received after ``since``; return its ``keys`` as ints."""
        return counts(self.wait_for(lambda s: True, 'a status', since), keys)

    def statuses(self, since=None):
        """Return [(receipt time, status)] of this node's statuses."""
        return [(t, s) for t, m in self.recorder.items(since=since)
                for s in m.status if s.name == self.name]

    def wait_for(self, predicate, what, since=None, timeout=TIMEOUT):
        """Wait for a status satisfying ``predicate``; return it."""
        def found():
            hits = [s for _, s in self.statuses(since) if predicate(s)]
            return hits[-1] if hits else None
        return wait_until(found, timeout, what)


def values(status):
    """Return the key-value pairs of a status as a dict."""
    return {kv.key: kv.value for kv in status.values}


def counts(status, keys):
    """Return the values of a status's ``keys`` as ints."""
    return [int(values(status)[key]) for key in keys]


class Recorder:
    """Everything received on one topic, with the monotonic receipt time of each message."""

    def __init__(self, node, msg_type, topic, depth=5000):
        self.topic = topic
        self._lock = threading.Lock()
        self._items = []
        self.subscription = node.create_subscription(msg_type, topic, self._callback, depth)

    def _callback(self, msg):
        with self._lock:
            self._items.append((time.monotonic(), msg))

    def items(self, since=None, until=None):
        """Return ``[(receipt_time, msg)]`` received in ``[since, until]``."""
        with self._lock:
            items = list(self._items)
        return [(t, m) for t, m in items
                if (since is None or t >= since) and (until is None or t <= until)]

    def last(self):
        """Return the last message received, or None (cheap: no copy of the list)."""
        with self._lock:
            return self._items[-1][1] if self._items else None

    def messages(self, since=None, until=None):
        """Return the messages received in ``[since, until]``."""
        return [m for _, m in self.items(since, until)]

    def count(self):
        """Return how many messages were received so far."""
        with self._lock:
            return len(self._items)

    def clear(self):
        """Forget what was received."""
        with self._lock:
            self._items.clear()

    def wait_for(self, count=1, timeout=TIMEOUT):
        """Wait until at least ``count`` messages were received in all; return the first."""
        wait_until(lambda: self.count() >= count, timeout,
                   f'{count} message(s) on {self.topic}')
        with self._lock:
            return self._items[0]

    def record(self, duration):
        """Return the messages received during the next ``duration`` seconds."""
        start = time.monotonic()
        time.sleep(duration)
        return self.messages(since=start)

    def wait_for_publisher(self, timeout=TIMEOUT):
        """Wait until this subscription is matched with a publisher."""
        sub = self.subscription
        wait_until(lambda: sub.get_publisher_count() > 0, timeout,
                   f'a publisher on {self.topic}')


#: The probe's entity kinds, with the node's method that destroys one.
ENTITY_KINDS = (('subscriptions', 'destroy_subscription'), ('publishers', 'destroy_publisher'),
                ('clients', 'destroy_client'), ('services', 'destroy_service'),
                ('timers', 'destroy_timer'))


class RosHarness:
    """An rclpy context and a probe node spinning in a background thread."""

    def __init__(self):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.context = Context()
        # No rclpy signal handlers in the test process: Ctrl-C must stop pytest.
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node('cpg_gait_test_probe', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        #: The probe's own entities (its parameter services and events), never destroyed.
        self.own = self.entities()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name='rclpy-spin', daemon=True)
        self._thread.start()

    def _spin(self):
        from rclpy._rclpy_pybind11 import InvalidHandle
        from rclpy.executors import ExternalShutdownException
        while not self._stop.is_set() and self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except ExternalShutdownException:
                return
            except InvalidHandle:
                # A test destroyed a client, publisher or subscription of the probe while
                # the executor was adding it to its wait set (rclpy does not guard that
                # race). Seen under load: the thread died, and every later test received
                # nothing. The next wait set no longer holds the entity.
                continue

    def entities(self):
        """Return ``{kind: set of entities}`` of the probe node (:data:`ENTITY_KINDS`)."""
        return {kind: set(getattr(self.node, kind)) for kind, _ in ENTITY_KINDS}

    def destroy_since(self, before):
        """Destroy the probe's entities that are not in ``before`` (:meth:`entities`)."""
        for kind, destroy in ENTITY_KINDS:
            for entity in set(getattr(self.node, kind)) - before[kind]:
                getattr(self.node, destroy)(entity)

    def close(self):
        """Stop spinning, destroy the probe node and shut the context down."""
        import rclpy
        self._stop.set()
        self._thread.join(5.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    # -- topics ----------------------------------------------------------------------------

    def recorder(self, topic, msg_type=None, depth=5000):
        """Return a :class:`Recorder` of ``topic`` (``JointState`` unless told)."""
        if msg_type is None:
            from sensor_msgs.msg import JointState
            msg_type = JointState
        return Recorder(self.node, msg_type, topic, depth)

    def publisher(self, topic, msg_type=None, depth=10, wait=True):
        """Return a publisher; by default wait until a subscriber is matched."""
        if msg_type is None:
            from sensor_msgs.msg import JointState
            msg_type = JointState
        pub = self.node.create_publisher(msg_type, topic, depth)
        if wait:
            wait_until(lambda: pub.get_subscription_count() > 0, TIMEOUT,
                       f'a subscriber on {topic}')
        return pub

    # -- parameters ------------------------------------------------------------------------

    def parameter_client(self, remote_node, timeout=TIMEOUT):
        """Return an ``AsyncParameterClient`` of ``remote_node`` whose services are up."""
        from rclpy.parameter_client import AsyncParameterClient
        client = AsyncParameterClient(self.node, remote_node)
        if not client.wait_for_services(timeout_sec=timeout):
            pytest.fail(f'the parameter services of {remote_node} did not appear '
                        f'within {timeout:g} s')
        # Each of the six services answers once: requests that change nothing, sent again
        # until answered (see answered), so that no later call of a test loses its answer.
        probe = ['use_sim_time']
        for name, call in (('list_parameters', lambda: client.list_parameters(probe, 1)),
                           ('get_parameters', lambda: client.get_parameters(probe)),
                           ('describe_parameters', lambda: client.describe_parameters(probe)),
                           ('get_parameter_types', lambda: client.get_parameter_types(probe)),
                           ('set_parameters', lambda: client.set_parameters([])),
                           ('set_parameters_atomically',
                            lambda: client.set_parameters_atomically([]))):
            self.answered(call, timeout, f'an answer of {remote_node}/{name}')
        return client

    def answered(self, call, timeout=TIMEOUT, what='a service response'):
        """
        Send a request by ``call()`` (it returns the future) until one is answered; return it.

        Only for requests that change nothing when sent twice. A client whose service is
        available has matched the server's endpoints, but the server may not yet have matched
        the client's response reader: Fast DDS then drops the answer (it waits 100 ms for the
        match), and a loaded CI run waited 15 s for an answer to a node's first request. A
        request sent again once both sides know each other is answered.
        """
        futures, sent = [call()], [time.monotonic()]

        def answer():
            done = next((future for future in futures if future.done()), None)
            if done is None and time.monotonic() > sent[0] + RESEND_S:
                futures.append(call())
                sent[0] = time.monotonic()
            return done

        return wait_until(answer, timeout, lambda: f'{what} ({len(futures)} requests sent)',
                          poll=0.001).result()

    def result(self, future, timeout=TIMEOUT, what='a service response'):
        """Wait for a future completed by the spinning thread; return its result."""
        wait_until(future.done, timeout, what, poll=0.001)
        return future.result()

    def set_parameters(self, client, values, atomic=False):
        """
        Set ``{name: value}`` on the remote node as ``ros2 param set`` does.

        Returns the list of ``SetParametersResult`` (one per value; one in all when
        ``atomic``).
        """
        from rclpy.parameter import Parameter
        params = [Parameter(name, value=value) for name, value in values.items()]
        if atomic:
            return [self.result(client.set_parameters_atomically(params)).result]
        return list(self.result(client.set_parameters(params)).results)

    def get_parameters(self, client, names):
        """Return ``{name: value}`` of the remote node's parameters."""
        from rclpy.parameter import parameter_value_to_python
        response = self.result(client.get_parameters(list(names)))
        return {name: parameter_value_to_python(value)
                for name, value in zip(names, response.values)}


class NodeProcess:
    """One ``cpg_node`` process, its output in files."""

    def __init__(self, args, workdir, label='cpg_node', env=None, executable=CPG_NODE):
        self.args = [str(executable)] + [str(a) for a in args]
        self.label = label
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        self.stdout_path = workdir / f'{label}.stdout'
        self.stderr_path = workdir / f'{label}.stderr'
        environment = dict(os.environ)  # whole: the wheel bootstrap needs LD_LIBRARY_PATH
        environment['PYTHONUNBUFFERED'] = '1'
        environment.update(env or {})
        with open(self.stdout_path, 'wb') as out, open(self.stderr_path, 'wb') as err:
            self.started_at = time.monotonic()
            self.popen = subprocess.Popen(self.args, stdout=out, stderr=err, env=environment,
                                          cwd=str(PACKAGE_ROOT))
        self.stopped_in = None

    @property
    def stdout(self):
        """Return what the process wrote on stdout so far."""
        return self.stdout_path.read_text(errors='replace')

    @property
    def stderr(self):
        """Return what the process wrote on stderr so far."""
        return self.stderr_path.read_text(errors='replace')

    @property
    def output(self):
        """Return stdout and stderr together."""
        return self.stdout + self.stderr

    def wait(self, timeout=TIMEOUT):
        """Wait for the process to end by itself; return its exit code."""
        try:
            return self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            pytest.fail(f'{self.label} did not exit within {timeout:g} s:\n{self.output}')

    def stop(self, sig=signal.SIGINT, timeout=10.0):
        """Send ``sig`` and wait; return the exit code (SIGKILL only as a last resort)."""
        if self.popen.poll() is not None:
            return self.popen.returncode
        start = time.monotonic()
        self.popen.send_signal(sig)
        try:
            code = self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            pytest.fail(f'{self.label} ignored {signal.Signals(sig).name} for {timeout:g} s:'
                        f'\n{self.output}')
        self.stopped_in = time.monotonic() - start
        return code

    def kill(self):
        """SIGKILL the process (leaves Fast DDS shared memory behind: last resort only)."""
        if self.popen.poll() is None:
            self.popen.kill()
            self.popen.wait(10.0)

    def stacks(self, timeout=5.0):
        """
        Return every thread's stack, asked by SIGUSR1 of a running node ('' when it cannot).

        Only a ``cpg_node`` or ``walker_sim`` that has logged (its handler is installed before
        its first line) is asked: SIGUSR1 ends any other process.
        """
        if self.popen.poll() is not None or Path(self.args[0]).name not in STACK_EXECUTABLES:
            return ''
        before = self.stderr
        if not re.search(r'\[(INFO|WARN|ERROR)\]', before):
            return ''
        self.popen.send_signal(STACKS_SIGNAL)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and ' in main' not in self.stderr[len(before):]:
            time.sleep(0.05)
        return self.stderr[len(before):]

    def check_clean_exit(self, code):
        """Assert exit code 0 and no traceback on stderr."""
        assert code == 0, f'{self.label} exited with {code}:\n{self.output}'
        assert 'Traceback' not in self.stderr, f'{self.label} printed a traceback:\n{self.stderr}'


#: The launchers whose processes may still run (a failing test asks them for their stacks).
_LAUNCHERS = []


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """On a test's failure, add the stacks of every node still running to its report."""
    outcome = yield
    report = outcome.get_result()
    if report.when != 'call' or not report.failed:
        return
    for launcher in list(_LAUNCHERS):
        for process in list(launcher.processes):
            text = process.stacks()
            if text:
                report.sections.append((f'stacks of {process.label} (SIGUSR1)', text))


class NodeLauncher:
    """Start ``cpg_node`` processes; :meth:`close` stops them with SIGINT, checks exit 0."""

    def __init__(self, workdir):
        self.workdir = Path(workdir)
        self.processes = []
        _LAUNCHERS.append(self)

    def __call__(self, *args, label=None, env=None, executable=CPG_NODE):
        """Start ``cpg_node`` (or ``executable``) with ``args`` (e.g. ``'-p', 'omega:=4.0'``)."""
        label = label or f'{Path(executable).name}_{len(self.processes)}'
        process = NodeProcess(args, self.workdir, label, env, executable)
        self.processes.append(process)
        return process

    def close(self):
        """Stop every process still running; fail on an unclean exit."""
        failures = []
        for process in self.processes:
            if process.popen.poll() is not None:
                continue
            code = process.stop(signal.SIGINT)
            if code != 0 or 'Traceback' in process.stderr:
                failures.append(f'{process.label}: exit {code}\n{process.output}')
        self.processes.clear()
        if self in _LAUNCHERS:
            _LAUNCHERS.remove(self)
        if failures:
            pytest.fail('unclean node exit at teardown:\n' + '\n'.join(failures))


#: The session's :class:`RosHarness`, once a test has asked for ``ros``.
_HARNESS = []


@pytest.fixture(scope='session')
def ros():
    """Return the session's :class:`RosHarness`."""
    harness = RosHarness()
    _HARNESS.append(harness)
    yield harness
    _HARNESS.clear()
    harness.close()


def _probe_cleaned():
    """
    Yield once; then destroy what was made on the probe node meanwhile.

    Left behind, the probe's executor rebuilds a wait set of every subscription and client
    of the session at each turn, and takes one message per subscription per turn: 400 of
    each cost 83 ms a turn beside four busy loops, so late in the suite the probe took the
    100 Hz references slower than they came, and a test waited for what it had long been
    sent. A /clock publisher left behind also made the probe a second clock for walker_sim.
    """
    before = _HARNESS[0].entities() if _HARNESS else None
    yield
    if _HARNESS:
        _HARNESS[0].destroy_since(before or _HARNESS[0].own)


@pytest.fixture(autouse=True)
def _probe_cleaned_after_each_test():
    """Destroy the probe's subscriptions, publishers, clients... a test made."""
    yield from _probe_cleaned()


@pytest.fixture(autouse=True, scope='module')
def _probe_cleaned_after_each_module():
    """Destroy those that the module's class and module fixtures made."""
    yield from _probe_cleaned()


@pytest.fixture
def launch_node(tmp_path):
    """Return a :class:`NodeLauncher` whose processes end with the test."""
    launcher = NodeLauncher(tmp_path)
    yield launcher
    launcher.close()


@pytest.fixture(scope='class')
def launch_node_class(tmp_path_factory):
    """Return a :class:`NodeLauncher` whose processes end with the test class."""
    launcher = NodeLauncher(tmp_path_factory.mktemp('nodes'))
    yield launcher
    launcher.close()


#: Measured numbers ``(what, value)`` that the node tests report after the run.
MEASUREMENTS = []


def report(what, value):
    """Keep a measured number for the terminal summary (and print it for ``-s``)."""
    MEASUREMENTS.append((what, value))
    print(f'MEASURED {what}: {value}')


def pytest_terminal_summary(terminalreporter):
    """Print the numbers the node tests measured."""
    if MEASUREMENTS:
        terminalreporter.section('cpg_node measurements')
        for what, value in MEASUREMENTS:
            terminalreporter.write_line(f'{what}: {value}')

"""
Properties of the core under any input (hypothesis), through the node's own pure functions.

Any perturbation message through :func:`~cpg_gait.robot.inputs.parse_perturbation` and
``PatternGenerator.perturb``, any parameter value of any type through
:func:`~cpg_gait.robot.inputs.check_parameter`, ``PatternGenerator.resolve`` and ``set_target``:
the core advanced 10 ms later is always finite and within the guard of
``PatternGenerator.bounds()`` (which may have put it back on the limit cycle).
"""

import math

from conftest import report
from cpg_gait.core.network import ConfigError
from cpg_gait.core.network import load_network
from cpg_gait.core.network import unit_factor
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.inputs import check_parameter
from cpg_gait.robot.inputs import InputError
from cpg_gait.robot.inputs import PARAMETERS
from cpg_gait.robot.inputs import parse_perturbation
from cpg_gait.robot.inputs import SPECS
from hypothesis import event
from hypothesis import example
from hypothesis import given
from hypothesis import settings
from hypothesis import strategies as st
import numpy as np
import pytest

JOINTS = ['knee_a', 'hip', 'knee_b']
NETWORK = load_network(None)
TO_NETWORK = unit_factor('rad', NETWORK.unit)


# -- the core's state -------------------------------------------------------------------------

def out_of_bounds(gen):
    """Return what is wrong with the core's state ('' if finite and within its bounds)."""
    _, _, guard = gen.bounds()
    theta, dtheta = gen.positions, gen.velocities
    if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(dtheta))):
        return f'non-finite state {theta} {dtheta}'
    swings = gen.swings()
    if not np.all(np.array(swings) <= guard):
        return f'swings {swings} beyond the guard {guard}'
    return ''


def assert_on_limit_cycle_if_recovered(gen, recoveries):
    """Check that a guard trip left the core exactly on the limit cycle at its own phase."""
    if gen.recoveries == recoveries:
        return
    theta, dtheta = gen.limit_cycle_state(gen.phase)
    assert np.allclose(gen.positions, theta, rtol=0.0, atol=1e-9)
    assert np.allclose(gen.velocities, dtheta, rtol=0.0, atol=1e-9)


FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True),
    st.floats(-11.0, 11.0),
    st.sampled_from([math.nan, math.inf, -math.inf, 5e-324, -5e-324, 2.2e-308, 1e308, -1e308,
                     0.0, -0.0, 0.35, -0.35, 1.0, -1.0, 2.0, -2.0, 10.0, -10.0,
                     math.nextafter(1.0, 2.0), math.nextafter(10.0, 11.0)]))
W_LOW, W_HIGH = SPECS['omega'].low, SPECS['omega'].high
A_LOW, A_HIGH = SPECS['hip_amplitude'].low, SPECS['hip_amplitude'].high
GAITS = st.tuples(
    st.one_of(st.floats(W_LOW, W_HIGH), st.sampled_from([W_LOW, 1.0, 4.0, W_HIGH])),
    st.one_of(st.floats(A_LOW, A_HIGH), st.sampled_from([A_LOW, 0.8727, A_HIGH])))
LIMITS = st.tuples(st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 0.35, 1.0, 1.0])),
                   st.one_of(st.floats(0.0, 10.0), st.sampled_from([0.0, 2.0, 10.0, 10.0])))


@st.composite
def perturbation_messages(draw):
    """
    Draw (name, position, velocity, max_position, max_velocity).

    The message fields are consistent or not, within the limits or not, finite or not.
    """
    max_position, max_velocity = draw(LIMITS)
    valid_names = st.lists(st.sampled_from(JOINTS), min_size=1, max_size=3, unique=True)
    names = draw(st.one_of(
        valid_names, valid_names, valid_names,
        st.lists(st.one_of(st.sampled_from(JOINTS), st.text(max_size=6)), max_size=5)))

    def values(sane):
        sane_list = st.lists(sane, min_size=len(names), max_size=len(names))
        return st.one_of(st.just([]), sane_list, sane_list, sane_list,
                         st.lists(FLOATS, min_size=len(names), max_size=len(names)),
                         st.lists(FLOATS, max_size=5))

    def within(limit):
        return st.one_of(st.floats(-limit, limit), st.sampled_from([-limit, limit]))
    return (names, draw(values(within(max_position))), draw(values(within(max_velocity))),
            max_position, max_velocity)


def generator(omega, hip_amplitude_rad, phase=0.0):
    """Return a core of the node's network and gait, on its limit cycle at ``phase``."""
    gen = PatternGenerator(NETWORK, omega=omega, hip_amplitude=hip_amplitude_rad * TO_NETWORK)
    gen.reset('limit-cycle', phase)
    return gen


#: Examples run and guard trips seen by each property: {kind: [examples, trips]}.
FUZZED = {'perturbation': [0, 0], 'parameter': [0, 0]}


@settings(max_examples=400, deadline=None)
@given(message=perturbation_messages(), gait=GAITS, phase=st.floats(0.0, 2.0 * math.pi))
@example(message=(['hip'], [], [10.0], 0.35, 10.0), gait=(1.0, 0.8727), phase=0.0)
@example(message=(JOINTS, [1.0, -1.0, 1.0], [10.0, -10.0, 10.0], 1.0, 10.0),
         gait=(W_LOW, A_HIGH), phase=1.0)
@example(message=(JOINTS, [-1.0, 1.0, -1.0], [-10.0, 10.0, -10.0], 1.0, 10.0),
         gait=(W_HIGH, A_LOW), phase=4.0)
@example(message=(['knee_b'], [], [1e308], 0.35, 10.0), gait=(1.0, 0.8727), phase=0.0)
@example(message=(['knee_a'], [5e-324], [-5e-324], 0.0, 0.0), gait=(1.0, 0.8727), phase=0.0)
def test_any_perturbation_leaves_the_core_finite_and_in_bounds(message, gait, phase):
    names, positions, velocities, max_position, max_velocity = message
    omega, hip_amplitude = gait
    # The values the node can hold: its parameter checks and the core's accept them.
    check_parameter('omega', omega)
    check_parameter('hip_amplitude', hip_amplitude)
    check_parameter('max_perturbation_position', max_position)
    check_parameter('max_perturbation_velocity', max_velocity)
    gen = generator(omega, hip_amplitude, phase)
    assert not out_of_bounds(gen)
    before, recoveries = gen.y, gen.recoveries
    try:
        kicks = parse_perturbation(names, positions, velocities, JOINTS, max_position,
                                   max_velocity)
    except InputError as err:
        assert str(err), 'a refusal needs a reason'
        assert gen.y == before  # refused whole: nothing applied
        event('refused')
    else:
        gen.set_kick_limits(max_position, max_velocity, unit='rad')
        try:
            for index, delta_theta, delta_theta_dot in kicks:
                gen.perturb(index, delta_theta, delta_theta_dot, unit='rad')
        except ValueError as err:
            assert 'would swing' in str(err) or 'too fast' in str(err)
            event('refused by the guard')
        else:
            event(f'applied: {len(kicks)} kick(s)')
    t = gen.t
    gen.advance_to(t + 0.01)
    assert gen.t == t + 0.01
    problem = out_of_bounds(gen)
    assert not problem, problem
    # what the limits accept, the guard holds: an applied kick is never undone
    assert gen.recoveries == recoveries, 'an accepted kick tripped the guard'
    gen.advance_to(t + 0.3)
    assert gen.recoveries == recoveries, 'an accepted kick tripped the guard later'
    FUZZED['perturbation'][0] += 1
    FUZZED['perturbation'][1] += gen.recoveries - recoveries


ANY_VALUE = st.one_of(
    FLOATS, st.floats(0.0, 25.0), st.integers(), st.just(10 ** 400), st.booleans(),
    st.text(max_size=4), st.none(), st.binary(max_size=3),
    st.lists(st.text(max_size=3), max_size=4), st.lists(FLOATS, max_size=3),
    st.lists(st.sampled_from(['knee_a', 'hip', 'knee_b', 'x', '']), min_size=3, max_size=3),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2))
PARAMETER_NAMES = st.sampled_from([spec.name for spec in PARAMETERS] + ['use_sim_time', 'x'])


def acceptable_values(name):
    """Return a strategy of values of the parameter's type, mostly within its range."""
    spec = SPECS.get(name)
    if spec is None:
        return ANY_VALUE
    if spec.kind == 'double':
        return st.one_of(st.floats(spec.low, spec.high), st.sampled_from([spec.low, spec.high]))
    if spec.kind == 'string_array':
        return st.lists(st.text(min_size=1, max_size=4), min_size=3, max_size=3, unique=True)
    if spec.kind == 'bool':
        return st.booleans()
    return st.text(max_size=8)


@st.composite
def parameter_changes(draw):
    """Draw a (name, value) change: any value of any type, or one of the right kind."""
    name = draw(PARAMETER_NAMES)
    acceptable = acceptable_values(name)
    gait = st.sampled_from(['omega', 'hip_amplitude'])
    return draw(st.one_of(
        st.tuples(st.just(name), st.one_of(ANY_VALUE, acceptable, acceptable)),
        gait.flatmap(lambda n: st.tuples(st.just(n), acceptable_values(n)))))


@settings(max_examples=200, deadline=None)
@given(changes=st.lists(parameter_changes(), min_size=1, max_size=3),
       gait=GAITS, phase=st.floats(0.0, 2.0 * math.pi))
@example(changes=[('omega', W_HIGH), ('hip_amplitude', A_HIGH)], gait=(W_LOW, A_LOW), phase=0.0)
@example(changes=[('transition_time', 0.0), ('omega', W_LOW), ('hip_amplitude', A_LOW)],
         gait=(W_HIGH, A_HIGH), phase=2.0)
@example(changes=[('omega', math.nan), ('hip_amplitude', 10 ** 400)], gait=(1.0, 0.8727),
         phase=0.0)
def test_any_parameter_value_leaves_the_core_finite_and_in_bounds(changes, gait, phase):
    gen = generator(*gait, phase)
    gen.transition_time = 0.05  # short ramps, so that the whole ramp is checked
    recoveries = gen.recoveries
    for name, value in changes:  # one set_parameters call each, as the node checks them
        target = gen.target
        try:
            check_parameter(name, value)
            if name in ('omega', 'hip_amplitude'):
                gen.resolve(unit='rad', **{name: value})
        except InputError as err:
            assert str(err) and (name not in SPECS or name in str(err))
            event('refused by check_parameter')
        except ConfigError as err:
            assert str(err)
            assert gen.target == target  # refused: the target is unchanged
            event('refused by resolve')
        else:
            event(f'accepted: {name}')
            assert name in SPECS and isinstance(value, type(SPECS[name].default))
            if name in ('omega', 'hip_amplitude'):
                gen.set_target(unit='rad', **{name: value})
            elif name == 'transition_time':
                gen.transition_time = min(value, 0.05)
        t = gen.t
        gen.advance_to(t + 0.01)
        problem = out_of_bounds(gen)
        assert not problem, f'after {name} = {value!r}: {problem}'
    for _ in range(8):  # through the rest of the ramp, checked every 10 ms
        gen.advance_to(gen.t + 0.01)
        problem = out_of_bounds(gen)
        assert not problem, problem
    assert_on_limit_cycle_if_recovered(gen, recoveries)
    FUZZED['parameter'][0] += 1
    FUZZED['parameter'][1] += gen.recoveries - recoveries


@pytest.fixture(scope='module', autouse=True)
def report_fuzzing():
    """Report, after this module's tests, how often the properties tripped the guard."""
    yield
    for kind, (examples, trips) in FUZZED.items():
        if examples:
            report(f'fuzzing ({kind} property): examples / guard trips', f'{examples} / {trips}')

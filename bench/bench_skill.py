"""
Cost of the walking skill's pieces in the core (what the node adds per tick and per event).

* ``PatternGenerator.shift_phase`` (a touchdown's phase reset, run in the subscription
  callback) for shifts of 0.1, 0.3, 1.0 and 3.0 rad, forward and backward, at ω = 1 and 4;
* the output per tick: ``GaitSkill.output_in('rad')`` while walking and while blending,
  against ``PatternGenerator.state_in('rad')`` that the node called before;
* ``SpeedPolicy.split`` (one cmd_vel message).

Run: ``.venv/bin/python bench/bench_skill.py [--quick]``; prints the figures (µs).
"""

import argparse
import math

import benchlib
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
from cpg_gait.robot.skill import GaitSkill
from cpg_gait.robot.speed import SpeedPolicy

NET = load_network()


def settled(omega):
    """Return a generator a few cycles into its limit cycle."""
    gen = PatternGenerator(NET, omega=omega)
    end = 3.3 * 2 * math.pi / omega
    while gen.t < end:
        gen.advance_to(min(gen.t + 1.0, end))
    return gen


def bench_shift(number, repeat):
    """Print µs per phase shift, by ω and shift."""
    print('shift_phase [µs per call, best / median]')
    for omega in (1.0, 4.0):
        for delta in (0.1, 0.3, 1.0, 3.0, -0.3, -1.0, -3.0):
            gen = settled(omega)
            y, half = gen.y, gen.half

            def shift(gen=gen, y=y, half=half, delta=delta):
                gen.y, gen.half = y, half
                gen.shift_phase(delta)
            best, median = benchlib.per_call_us(shift, number, repeat)
            print(f'  omega {omega:g} rad/s, shift {delta:+.1f} rad: {best:8.0f} / {median:8.0f}')


def bench_output(number, repeat):
    """Print µs per tick of the output, walking and blending, against state_in."""
    gen = settled(4.0)
    skill = GaitSkill(gen)
    best, median = benchlib.per_call_us(lambda: gen.state_in('rad'), number, repeat)
    print(f'state_in(rad) (the node before): {best:.2f} / {median:.2f} µs')
    best, median = benchlib.per_call_us(lambda: skill.output_in('rad'), number, repeat)
    print(f'output_in(rad) walking:          {best:.2f} / {median:.2f} µs')
    skill.walk(False)
    skill.posture.update(gen.t)
    best, median = benchlib.per_call_us(lambda: skill.output_in('rad'), number, repeat)
    print(f'output_in(rad) blending:         {best:.2f} / {median:.2f} µs')
    best, median = benchlib.per_call_us(lambda: gen.phase, number, repeat)
    print(f'phase (gait_phase):              {best:.2f} / {median:.2f} µs')


def bench_speed(number, repeat):
    """Print µs per speed split."""
    policy = SpeedPolicy()
    best, median = benchlib.per_call_us(lambda: policy.split(0.7), number, repeat)
    print(f'SpeedPolicy.split:               {best:.2f} / {median:.2f} µs')


def main():
    """Run the benchmarks and print their figures."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true')
    quick = parser.parse_args().quick
    bench_shift(*((5, 3) if quick else (30, 5)))
    bench_output(*((2000, 3) if quick else (20000, 5)))
    bench_speed(*((200, 3) if quick else (2000, 5)))


if __name__ == '__main__':
    main()

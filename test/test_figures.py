"""Tests of the paper's figures (Figs 10-16 and the perturbation figure)."""

import math

from cpg_gait.cli.figures import _sample
from cpg_gait.cli.figures import amplitude_recovery
from cpg_gait.cli.figures import FIGURE_NAMES
from cpg_gait.cli.figures import make_figures
from cpg_gait.cli.figures import SKILL_OMEGA
from cpg_gait.cli.figures import skill_runs
from cpg_gait.cli.figures import SKILL_START
from cpg_gait.cli.figures import SKILL_STOP
from cpg_gait.cli.figures import SKILL_TOUCHDOWN_EARLY
from cpg_gait.core.network import load_network
from cpg_gait.core.pattern_generator import PatternGenerator
import matplotlib
import matplotlib.image
import numpy as np
import pytest

PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
#: These tests check the files, not the runs' accuracy: a 5 ms step draws them 5 times sooner.
FIGURE_STEP = 5e-3


@pytest.fixture(scope='module')
def figures(tmp_path_factory):
    """Return the paths written by one run of make_figures into a fresh directory."""
    matplotlib.use('Agg')
    outdir = tmp_path_factory.mktemp('figures')
    return outdir, make_figures(outdir, step=FIGURE_STEP)


@pytest.mark.slow
def test_every_figure_is_written(figures):
    """Every expected file is written and returned, in the order of FIGURE_NAMES."""
    outdir, paths = figures
    assert [p.name for p in paths] == list(FIGURE_NAMES)
    for name in ('fig10_angles.png', 'fig11_phase.png', 'fig12_gait_50.png',
                 'fig13_gait_40.png', 'fig14_gait_30.png', 'fig15_hip_frequency.png',
                 'fig16_knee_frequency.png', 'perturbation_recovery.png',
                 'walk_stand_reset.png'):
        assert (outdir / name).is_file(), name


@pytest.mark.slow
@pytest.mark.parametrize('name', FIGURE_NAMES)
def test_figure_is_a_readable_non_blank_png(figures, name):
    """A figure is a PNG that matplotlib reads back, larger than 10 kB and not blank."""
    outdir, _ = figures
    path = outdir / name
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > 10_000
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 500
    rgb = image[..., :3].astype(float)
    assert rgb.std() > 0.05  # not a blank (single-colour) canvas
    assert (rgb < 0.5).mean() > 0.002  # some dark ink: text, axes, curves


def test_sample_times_and_events():
    """_sample samples every dt and applies an event exactly at its time."""
    gen = PatternGenerator(load_network(), start='limit-cycle')
    calls = []

    def kick(g):
        calls.append(g.t)
        g.perturb(0, 0.0, 20.0)

    t, theta, dtheta = _sample(gen, 1.0, dt=0.01, events=[(0.505, kick)])
    assert t.shape == (101,) and theta.shape == (101, 3) and dtheta.shape == (101, 3)
    assert np.allclose(np.diff(t), 0.01)
    assert calls == [pytest.approx(0.505)]
    assert gen.t == pytest.approx(1.0)
    # the kick shows as a jump of θ̇3 between the samples around it
    jumps = np.abs(np.diff(dtheta[:, 0]))
    assert int(np.argmax(jumps)) == 50 and jumps.max() > 10.0


def _gait(t, amplitude):
    """Return (θ, θ̇) of an ideal gait-like signal: the hip and two knees at 2ω."""
    theta = np.stack((20 + amplitude * np.cos(2 * t), 50 * np.cos(t),
                      -20 + amplitude * np.cos(2 * t)), axis=1)
    dtheta = np.stack((-2 * amplitude * np.sin(2 * t), -50 * np.sin(t),
                       -2 * amplitude * np.sin(2 * t)), axis=1)
    return theta, dtheta


def test_amplitude_recovery_counts_cycles():
    """The recovery ends with the last hip cycle whose amplitudes are off by > 5 %."""
    t = np.arange(0.0, 20 * 2 * math.pi, 0.01)
    reference = _gait(t, 20.0)
    kicked_amplitude = np.where(t < 5 * 2 * math.pi, 20.0,
                                np.where(t < 8 * 2 * math.pi, 25.0, 20.2))
    kicked = _gait(t, kicked_amplitude)
    seconds = amplitude_recovery(t, kicked, reference, t_kick=5.3 * 2 * math.pi)
    # cycles [5, 8) are off by 25 %, from 8 on within 1 %: recovered at the start of cycle 8
    assert seconds / (2 * math.pi) == pytest.approx(8.0 - 5.3, abs=0.02)
    assert amplitude_recovery(t, reference, reference, t_kick=5.3 * 2 * math.pi) == 0.0
    never = _gait(t, np.where(t < 5 * 2 * math.pi, 20.0, 25.0))
    assert math.isinf(amplitude_recovery(t, never, reference, t_kick=5.3 * 2 * math.pi))


def test_the_skill_figure_stops_starts_and_resets_the_phase():
    """The skill run stands between stop and start and the touchdown shifts its phase."""
    net = load_network()
    t, theta, plain, phase, phase_plain, t_touchdown = skill_runs(net)
    standing = (t > SKILL_STOP + 3.5 / 2.0 + 0.01) & (t < SKILL_START)   # blend 3.5 rad
    np.testing.assert_allclose(theta[standing], np.tile([3.0, 0.0, -3.0], (standing.sum(), 1)))
    before, after = t < t_touchdown - 0.01, t > t_touchdown - 0.01
    np.testing.assert_array_equal(theta[before], plain[before])
    shift = (phase[after] - phase_plain[after] + math.pi) % (2 * math.pi) - math.pi
    # spread over half a hip cycle (core.phase_warp): from 0, never back, then all of it
    arrived = t[after] > t_touchdown + math.pi / SKILL_OMEGA + 0.01
    assert abs(shift[0]) < 0.01 and np.all(np.diff(shift[~arrived]) > -1e-3)
    np.testing.assert_allclose(shift[arrived], SKILL_TOUCHDOWN_EARLY, atol=0.02)

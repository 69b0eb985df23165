"""``cpg_sim walk`` and ``walk-preset``: the JSON keys, the plot, bad input."""

import json

from cpg_gait.cli.cpg_sim import main
from cpg_gait.walker.plot import plot_windows
import pytest

pytest.importorskip('mujoco')

KEYS = {'mode', 'duration_s', 'fell', 'fall_time_s', 'distance_m', 'speed_mps',
        'predicted_speed_mps', 'tracking_rms_deg', 'torque_saturation_fraction',
        'swing_scuff_fraction', 'stance_slip_mps', 'real_time_factor'}


def test_walk_writes_exactly_the_json_keys_and_a_plot(tmp_path):
    out, png = tmp_path / 'w.json', tmp_path / 'w.png'
    assert main(['walk', '--mode', 'boom', '--omega', '3', '--hip-amplitude-deg', '40',
                 '--duration', '3', '--push', '1.5:150:0.2', '--json', str(out),
                 '--plot', str(png)]) == 0
    data = json.loads(out.read_text())
    assert set(data) == KEYS
    assert data['mode'] == 'boom' and data['duration_s'] == 3.0 and not data['fell']
    assert data['distance_m'] > 0.5
    assert set(data['tracking_rms_deg']) == {'right_hip', 'right_knee', 'right_ankle',
                                             'left_hip', 'left_knee', 'left_ankle'}
    assert png.stat().st_size > 10000


@pytest.mark.parametrize('args, message', [
    (['--mode', 'flying'], '--mode'),
    (['--push', '1:150'], 'T:FX:DUR'),
    (['--push', '1:abc:0.2'], 'force'),
    (['--omega', 'nan'], 'omega'),
    (['--phase-reset-gain', '2'], 'phase reset gain'),
    (['--phase-reset-spread', '0'], 'phase reset spread'),
    (['--network', '/nonexistent.yaml'], 'nonexistent'),
    (['--plot-window', '0.05'], 'A:B'),
    (['--plot-window', 'x:0.1'], 'A'),
    (['--plot-window', '0.05:0.5'], 'B'),
    (['--plot-window', '0.08:0.02'], 'after A'),
])
def test_walk_refuses_bad_input_naming_it(args, message, capsys):
    assert main(['walk', '--duration', '0.1'] + args) == 2
    assert message in capsys.readouterr().err


def test_plot_windows_default_to_the_whole_short_run_else_the_end_and_every_push():
    assert plot_windows(12.0) == [(0.0, 12.0)]
    assert plot_windows(19.9, [(15.0, 150.0, 0.2)]) == [(0.0, 19.9)]
    assert plot_windows(30.0) == [(26.0, 30.0)]
    assert plot_windows(30.0, [(15.0, 150.0, 0.2)]) == [(14.0, 17.2), (26.0, 30.0)]
    # pushes near each other or near the end share a span; one at 0 starts at 0
    assert plot_windows(30.0, [(0.5, 100.0, 0.1), (15.0, 150.0, 0.2), (16.0, -150.0, 0.2),
                               (27.0, 50.0, 0.5)]) == [(0.0, 2.6), (14.0, 18.2), (26.0, 30.0)]
    assert plot_windows(30.0, [(15.0, 150.0, 0.2)], window=(3.0, 5.5)) == [(3.0, 5.5)]


def test_walk_plot_takes_its_window_and_keeps_the_legend_off_the_data(tmp_path, monkeypatch):
    from cpg_gait.walker import plot
    drawn = []
    real = plot.plot_walk
    monkeypatch.setattr(plot, 'plot_walk', lambda *a, **k: drawn.append(real(*a, **k)))
    png = tmp_path / 'w.png'
    assert main(['walk', '--mode', 'hung', '--duration', '2', '--push', '1:150:0.2',
                 '--plot', str(png), '--plot-window', '0.5:1.5']) == 0
    assert drawn == [{'spans': [(0.5, 1.5)], 'legend_outside': True}]
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    drawn.clear()
    assert main(['walk', '--mode', 'hung', '--duration', '2', '--plot', str(png)]) == 0
    assert drawn == [{'spans': [(0.0, 2.0)], 'legend_outside': True}]

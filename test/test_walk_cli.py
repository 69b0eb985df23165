"""``cpg_sim walk`` and ``walk-preset``: the JSON keys, the plot, bad input."""

import json

from cpg_gait.cli.cpg_sim import main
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
    (['--network', '/nonexistent.yaml'], 'nonexistent'),
])
def test_walk_refuses_bad_input_naming_it(args, message, capsys):
    assert main(['walk', '--duration', '0.1'] + args) == 2
    assert message in capsys.readouterr().err

"""
The SIMBICON baseline on the walker's own body: what the free CPG walker is measured against.

Yin, Loken and van de Panne (2007), "SIMBICON: simple biped locomotion control": per leg a
state of fixed duration ("flex and reach", ``dt``) and a state that ends when the swing foot
touches down; in each, PD targets for the swing hip (in the world frame, moved by
c_d·d + c_v·v with d the horizontal distance of the centre of mass ahead of the stance ankle
and v its velocity), the knees and the ankles. The stance hip holds the torso:
τ_stance = τ_torso − τ_swing. The walker's own client (cpg_gait.walker.body.WalkerSim, mode
free) does that last part and clips every torque at the model's limits, so both controllers
drive exactly the same body with the same low-level control; only the references differ.

The paper's "walk" values (its Table 1) with a forward torso target (without one this body
walks backwards). Run ``python bench/simbicon.py`` for the 30 s walk and the push trials; the
figures go into bench/simbicon.json and bench_free.py's table.
"""

import argparse
from dataclasses import dataclass, replace
import json
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cpg_gait.robot.robot_map import load_robot_map  # noqa: E402
from cpg_gait.walker.body import load_controller, TIMESTEP, WalkerSim  # noqa: E402
import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / 'simbicon.json'
FALL_HEIGHT, FALL_PITCH = 0.5, 1.0


@dataclass(frozen=True)
class State:
    """One state's targets [rad] (SIMBICON's Table 1, walk)."""

    c_d: float
    c_v: float
    swing_hip: float
    swing_knee: float
    swing_ankle: float
    stance_knee: float
    stance_ankle: float


#: SIMBICON's walk: state 0 (dt 0.3 s, flex and reach) then state 1 (until touchdown).
WALK = (State(0.0, 0.2, 0.5, -1.1, 0.6, -0.05, 0.0),
        State(2.2, 0.0, -0.1, -0.05, 0.15, -0.1, 0.0))
DT = 0.3
TORSO = 0.1      # rad forward: the target the stance hip holds
GAINS = {'hip': (300.0, 30.0), 'knee': (300.0, 30.0), 'ankle': (300.0, 30.0)}


class Simbicon:
    """The SIMBICON state machine, producing the walker's joint references each step."""

    def __init__(self, sim, states=WALK, dt=DT):
        self.sim, self.states, self.dt = sim, states, dt
        names = sim.robot.joint_names
        self.index = {n: names.index(n) for n in names}
        self.swing, self.state, self.since = 'left', 0, 0.0

    def com(self):
        data = self.sim.data
        return data.subtree_com[1][[0, 2]], data.cvel[1]

    def references(self, t):
        sim = self.sim
        stance = 'right' if self.swing == 'left' else 'left'
        leg = {'left': 'leg_a', 'right': 'leg_b'}
        if self.state == 0 and t - self.since >= self.dt:
            self.state = 1
        elif self.state == 1 and sim.loaded(leg[self.swing]):
            self.swing, stance = stance, self.swing
            self.state, self.since = 0, t
        s = self.states[self.state]
        _, _, pitch, vx, _, _ = sim.torso()
        ankle_x = sim.data.xanchor[sim.model.body_jntadr[sim.model.body(f'{stance}_foot').id]][0]
        d = sim.data.subtree_com[1][0] - ankle_x
        q = np.zeros(len(self.index))
        q[self.index[f'{self.swing}_hip']] = s.swing_hip + s.c_d * d + s.c_v * vx + pitch
        q[self.index[f'{self.swing}_knee']] = s.swing_knee
        q[self.index[f'{self.swing}_ankle']] = s.swing_ankle
        q[self.index[f'{stance}_hip']] = sim.positions[self.index[f'{stance}_hip']]
        q[self.index[f'{stance}_knee']] = s.stance_knee
        q[self.index[f'{stance}_ankle']] = s.stance_ankle
        return q


def walk(duration=30.0, pushes=()):
    """Walk SIMBICON free from standing; return (distance [m], fell, fall time [s])."""
    robot = load_robot_map('walker')
    controller = replace(load_controller(mode='free'), gains=GAINS, torso_pitch=TORSO,
                         balance=(300.0, 30.0), stance_ankle=None,
                         bias_feedforward=False, stance_feedforward=False)
    sim = WalkerSim(robot, controller, 'free')
    sim.reset([0.0] * len(robot.joint_names))
    machine = Simbicon(sim)
    zero = np.zeros(len(robot.joint_names))
    x0, standing = sim.pose()[0], sim.standing_height()
    for k in range(1, int(round(duration / TIMESTEP)) + 1):
        t = k * TIMESTEP
        sim.push_force = sum(f for a, f, w in pushes if a <= t < a + w)
        sim.step(machine.references(t), zero, zero)
        x, z, pitch = sim.pose()
        if z < FALL_HEIGHT * standing or abs(pitch) > FALL_PITCH:
            return x - x0, True, round(t, 3)
    return sim.pose()[0] - x0, False, None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--duration', type=float, default=30.0)
    parser.add_argument('--quick', action='store_true', help='the walk only, 10 s')
    args = parser.parse_args(argv)
    duration = 10.0 if args.quick else args.duration
    distance, fell, when = walk(duration)
    result = {'duration_s': duration, 'distance_m': round(distance, 2), 'fell': fell,
              'fall_time_s': when, 'pushes': {}}
    print(f'SIMBICON walk: {duration:g} s, {distance:.2f} m, '
          + (f'fell at {when} s' if fell else 'no fall'))
    if not args.quick:
        for force in (100.0, -100.0, 150.0, -150.0):
            survived = 0
            for k in range(4):   # four onsets across one step after 10 s of walking
                onset = 10.0 + 0.1 * k
                _, fell, _ = walk(16.0, pushes=[(onset, force, 0.2)])
                survived += not fell
            result['pushes'][f'{force:+.0f} N'] = f'{survived}/4'
            print(f'  push {force:+.0f} N x 0.2 s: survived {survived} of 4')
    OUT.write_text(json.dumps(result, indent=2) + '\n')
    print(f'wrote {OUT}')
    return 0


if __name__ == '__main__':
    sys.exit(main())

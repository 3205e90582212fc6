"""The profile benchmark runs and prints every part (no timing asserted)."""

import os
import subprocess
import sys

from tests.test_launch import ROOT


def test_profile_prints_every_part_and_its_limit():
  proc = subprocess.run(
      [sys.executable, '-m', 'benchmarks.profile',
       '--config=configs/reacher3.py', '--config.num_seeds=2',
       '--config.episodes=4', '--config.ppo.rollout_length=16',
       '--config.ppo.num_envs=2', '--method=apgt_a0.5'],
      capture_output=True, text=True, cwd=ROOT, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-3000:]
  out = proc.stdout
  assert 'reacher3/g apgt_a0.5: 2 runs x 2 envs, 4 episodes' in out
  for part in ('physics', 'simulation overhead', '| act |', '| update |',
               'launcher', '- report', 'Python start-up', '| total |',
               'bare `mj_step` loop', 'of which matmuls', 'peak memory'):
    assert part in out, part

"""Headless rendering of both cameras, and rollouts saved as GIF."""

import os
import subprocess
import sys

import numpy as np
import pytest

import hetero_suite
from hetero_suite import rendering


@pytest.mark.parametrize('camera', ['fixed', 'follow'])
def test_render_both_cameras(camera):
  env = hetero_suite.load('insert4', 'g', task_kwargs={'random': 0})
  env.reset()
  frame = env.physics.render(48, 64, camera_id=camera)
  assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
  assert frame.std() > 0


def test_save_rollout_gif(tmp_path):
  env = hetero_suite.load('reacher4', 'g', task_kwargs={'random': 0})
  path = tmp_path / 'r.gif'
  frames = rendering.save_rollout(
      env, rendering.random_policy(np.random.RandomState(0)), str(path),
      num_steps=5, height=32, width=32)
  assert frames.shape == (6, 32, 32, 3)
  assert path.stat().st_size > 0
  with pytest.raises(ValueError, match='.avi'):
    rendering.save_frames(frames, str(tmp_path / 'x.avi'))
  assert sorted(os.listdir(tmp_path)) == ['r.gif']  # No temp files left.


def test_cli_bad_domain_is_one_line(tmp_path):
  proc = subprocess.run(
      [sys.executable, '-m', 'hetero_suite.rendering', '--domain=nope4',
       f'--output={tmp_path / "a.gif"}'], capture_output=True, text=True,
      check=False)
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  assert proc.stderr.strip().count('\n') == 0 and 'nope4' in proc.stderr


def test_save_rollout_mp4(tmp_path):
  pytest.importorskip('imageio_ffmpeg')
  env = hetero_suite.load('reacher2', 'g', task_kwargs={'random': 0})
  path = tmp_path / 'r.mp4'
  rendering.save_rollout(env, rendering.random_policy(np.random.RandomState(0)),
                         str(path), num_steps=4, height=32, width=32)
  assert path.stat().st_size > 0
  assert sorted(os.listdir(tmp_path)) == ['r.mp4']

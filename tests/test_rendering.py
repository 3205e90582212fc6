"""Headless rendering of both cameras, and rollouts saved as GIF."""

import os
import subprocess
import sys

import imageio.v2 as imageio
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


def _no_render(env, monkeypatch):
  """Makes any rendering or reset of `env` fail the test."""
  def fail(*args, **kwargs):
    raise AssertionError('rendered or reset before the input was checked')
  monkeypatch.setattr(env.physics, 'render', fail)
  monkeypatch.setattr(env, 'reset', fail)


def _never_called(time_step, action_spec):
  raise AssertionError('policy called before the input was checked')


def test_save_rollout_missing_dir_raises_before_rendering(tmp_path,
                                                          monkeypatch):
  env = hetero_suite.load('reacher2', 'g')
  _no_render(env, monkeypatch)
  missing = tmp_path / 'no' / 'such'
  with pytest.raises(ValueError, match='does not exist') as err:
    rendering.save_rollout(env, _never_called, str(missing / 'r.gif'),
                           num_steps=3)
  assert repr(str(missing)) in str(err.value)
  assert os.listdir(tmp_path) == []


@pytest.mark.parametrize('camera', ['top', 'Fixed', '', 2, True])
def test_unknown_camera_lists_model_cameras(tmp_path, monkeypatch, camera):
  env = hetero_suite.load('insert3', 'g')
  _no_render(env, monkeypatch)
  for call in (
      lambda: rendering.save_rollout(env, _never_called,
                                     str(tmp_path / 'r.gif'), num_steps=3,
                                     camera_id=camera),
      lambda: rendering.render_rollout(env, _never_called, 3, camera)):
    with pytest.raises(ValueError, match='valid cameras: fixed, follow, both'
                       ) as err:
      call()
    assert repr(camera) in str(err.value)
  assert os.listdir(tmp_path) == []


def test_camera_names_come_from_the_model():
  env = hetero_suite.load('reacher3', 'G1')
  assert rendering.camera_names(env.physics) == ('fixed', 'follow')
  assert rendering.resolve_cameras(env.physics, 'both') == ['fixed', 'follow']
  assert rendering.resolve_cameras(env.physics, 1) == [1]


def _run_cli(*args):
  return subprocess.run(
      [sys.executable, '-m', 'hetero_suite.rendering', *args],
      capture_output=True, text=True, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))


@pytest.mark.parametrize('args, expected', [
    (['--camera=top'], "'top'; valid cameras: fixed, follow, both"),
    (['--output={tmp}/missing/a.gif'], "'{tmp}/missing' does not exist"),
])
def test_cli_bad_camera_or_dir_is_one_line(tmp_path, args, expected):
  args = [a.format(tmp=tmp_path) for a in args]
  if not any(a.startswith('--output=') for a in args):
    args.append(f'--output={tmp_path / "a.gif"}')
  proc = _run_cli('--domain=reacher2', '--steps=2', '--height=16',
                  '--width=16', *args)
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  assert proc.stderr.strip().count('\n') == 0
  assert proc.stderr.startswith('error: ')
  assert expected.format(tmp=tmp_path) in proc.stderr
  assert os.listdir(tmp_path) == []


def test_render_rollout_both_cameras_side_by_side():
  env = hetero_suite.load('insert4', 'g', task_kwargs={'random': 0})
  frames = rendering.render_rollout(
      env, rendering.random_policy(np.random.RandomState(0)), num_steps=2,
      camera_id='both', height=16, width=24)
  assert frames.shape == (3, 16, 48, 3)
  last = [env.physics.render(16, 24, camera_id=c) for c in ('fixed', 'follow')]
  np.testing.assert_array_equal(frames[-1], np.concatenate(last, axis=1))


def test_save_rollout_png_is_one_still(tmp_path):
  env = hetero_suite.load('reacher4', 'g', task_kwargs={'random': 3})
  path = tmp_path / 'r.png'
  frames = rendering.save_rollout(
      env, rendering.random_policy(np.random.RandomState(0)), str(path),
      camera_id='both', height=20, width=20, frame=2)
  assert frames.shape == (3, 20, 40, 3)
  np.testing.assert_array_equal(imageio.imread(path), frames[-1])
  assert sorted(os.listdir(tmp_path)) == ['r.png']
  with pytest.raises(ValueError, match='one frame'):
    rendering.save_frames(frames, str(tmp_path / 'x.png'))
  assert sorted(os.listdir(tmp_path)) == ['r.png']


def test_cli_png_both_cameras(tmp_path):
  path = tmp_path / 'insert4_g.png'
  proc = _run_cli('--domain=insert4', '--task=g', '--camera=both', '--seed=3',
                  '--height=32', '--width=32', f'--output={path}')
  assert proc.returncode == 0, proc.stderr
  image = imageio.imread(path)
  assert image.shape == (32, 64, 3) and image.dtype == np.uint8
  assert image[:, :32].std() > 0 and image[:, 32:].std() > 0
  assert sorted(os.listdir(tmp_path)) == ['insert4_g.png']

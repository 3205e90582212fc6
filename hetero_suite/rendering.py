"""Renders rollouts of suite tasks to GIF or MP4.

    MUJOCO_GL=egl python -m hetero_suite.rendering --domain=insert4 --task=g \
        --output=insert4.gif

renders headless (EGL, through Mesa on a CPU-only machine).
"""

import os

import imageio.v2 as imageio
import numpy as np

from hetero_suite import atomic

_FORMATS = ('.gif', '.mp4')


def random_policy(random):
  """A policy that draws uniform actions in [-1, 1]."""
  def policy(time_step, action_spec):
    del time_step
    return random.uniform(action_spec.minimum, action_spec.maximum,
                          size=action_spec.shape)
  return policy


def render_rollout(env, policy, num_steps=100, camera_id='fixed', height=240,
                   width=240):
  """Runs `policy` in `env` and returns the frames, [T, H, W, 3] uint8.

  Args:
    env: a `dm_env` environment with `.physics` (any `hetero_suite.load`).
    policy: `policy(time_step, action_spec) -> action`.
    num_steps: number of control steps; the rollout resets after an episode.
    camera_id: camera name or index: `fixed` (top-down) or `follow`.
    height, width: frame size in pixels.
  """
  action_spec = env.action_spec()
  time_step = env.reset()
  frames = [env.physics.render(height, width, camera_id=camera_id)]
  for _ in range(num_steps):
    time_step = env.step(policy(time_step, action_spec))
    frames.append(env.physics.render(height, width, camera_id=camera_id))
  return np.stack(frames)


def save_frames(frames, path, fps=25):
  """Writes frames to `path` (.gif or .mp4) atomically.

  Raises:
    ValueError: if the extension is not .gif or .mp4.
  """
  ext = os.path.splitext(path)[1].lower()
  if ext not in _FORMATS:
    raise ValueError(f'Unsupported video format {ext!r} for {path!r}; '
                     f'valid: {", ".join(_FORMATS)}.')
  # imageio picks the writer from the extension, which the temporary file
  # keeps.
  with atomic.atomic_open(path, 'wb') as f:
    if ext == '.gif':
      imageio.mimsave(f, list(frames), format='GIF', duration=1000 / fps,
                      loop=0)
    else:  # Needs imageio-ffmpeg, which writes to a path, not a file object.
      imageio.mimsave(f.name, list(frames), format='FFMPEG', fps=fps)


def save_rollout(env, policy, path, num_steps=100, camera_id='fixed',
                 height=240, width=240, fps=25):
  """Renders a rollout of `policy` in `env` and saves it as GIF or MP4."""
  frames = render_rollout(env, policy, num_steps, camera_id, height, width)
  save_frames(frames, path, fps)
  return frames


def main(argv):
  """Command line: renders a task with random actions."""
  del argv
  import hetero_suite  # pylint: disable=import-outside-toplevel
  env = hetero_suite.load(FLAGS.domain, FLAGS.task,
                          task_kwargs={'random': FLAGS.seed})
  policy = random_policy(np.random.RandomState(FLAGS.seed))
  save_rollout(env, policy, FLAGS.output, FLAGS.steps, FLAGS.camera)
  print(f'Wrote {FLAGS.steps} steps of {FLAGS.domain}/{FLAGS.task} to '
        f'{FLAGS.output}')


if __name__ == '__main__':
  os.environ.setdefault('MUJOCO_GL', 'egl')
  from absl import app
  from absl import flags
  FLAGS = flags.FLAGS
  flags.DEFINE_string('domain', 'insert4', 'Domain, e.g. reacher4, insert4.')
  flags.DEFINE_string('task', 'g', 'Task (goal) name.')
  flags.DEFINE_string('output', 'rollout.gif', 'Output .gif or .mp4 path.')
  flags.DEFINE_string('camera', 'fixed', 'Camera: fixed or follow.')
  flags.DEFINE_integer('steps', 100, 'Control steps to render.')
  flags.DEFINE_integer('seed', 0, 'Seed of the episode and the actions.')

  def _run(argv):
    try:
      main(argv)
    except ValueError as err:
      # One line, non-zero exit, no traceback.
      raise SystemExit(f'error: {err}') from None

  app.run(_run)

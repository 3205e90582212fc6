r"""Renders rollouts of suite tasks to GIF or MP4, or a still to PNG.

    MUJOCO_GL=egl python -m hetero_suite.rendering --domain=insert4 --task=g \
        --output=insert4.gif
    MUJOCO_GL=egl python -m hetero_suite.rendering --domain=insert4 --task=g \
        --camera=both --seed=3 --output=insert4_g.png

renders headless (EGL, through Mesa on a CPU-only machine). `--camera=both`
puts the `fixed` and `follow` cameras side by side; a `.png` output is one
still, by default the frame right after reset (`--frame` picks another).
"""

import os

import imageio.v2 as imageio
import numpy as np

from hetero_suite import atomic
from hetero_suite import checks

_VIDEO_FORMATS = ('.gif', '.mp4')
_STILL_FORMATS = ('.png',)
_FORMATS = _VIDEO_FORMATS + _STILL_FORMATS

# Camera choice that renders every camera of the model (`fixed` and `follow`)
# side by side, left to right in model order.
BOTH = 'both'


def random_policy(random):
  """A policy that draws uniform actions in the action spec's bounds.

  Args:
    random: a `numpy.random.RandomState`.

  Returns:
    `policy(time_step, action_spec) -> action`, as `render_rollout` takes.
  """
  def policy(time_step, action_spec):
    del time_step
    return random.uniform(action_spec.minimum, action_spec.maximum,
                          size=action_spec.shape)
  return policy


def camera_names(physics):
  """Returns the names of the model's cameras, in model order.

  Args:
    physics: a `dm_control.mujoco.Physics` (e.g. `env.physics`).

  Returns:
    A tuple of names; `('fixed', 'follow')` for every model of the suite.
  """
  model = physics.model
  return tuple(model.id2name(i, 'camera') for i in range(model.ncam))


def resolve_cameras(physics, camera_id):
  """Returns the cameras that `camera_id` stands for, as a list.

  Args:
    physics: a `dm_control.mujoco.Physics` (e.g. `env.physics`).
    camera_id: a camera name of the model (`fixed`, `follow`), `both` (every
      camera of the model, side by side), or an index (-1: the free camera).

  Returns:
    A list of camera names or indices for `physics.render`.

  Raises:
    ValueError: for an unknown camera, naming it and the valid choices.
  """
  names = camera_names(physics)
  if isinstance(camera_id, str):
    if camera_id == BOTH and names:
      return list(names)
    if camera_id and camera_id in names:
      return [camera_id]
  elif (isinstance(camera_id, (int, np.integer))
        and not isinstance(camera_id, (bool, np.bool_))):
    if -1 <= camera_id < len(names):
      return [int(camera_id)]
  raise ValueError(
      f'Unknown camera {camera_id!r}; valid cameras: {", ".join(names)}, '
      f'{BOTH} ({" and ".join(names)} side by side), or an index in '
      f'[-1, {len(names) - 1}] (-1: the free camera).')


def check_output(path):
  """Checks, before anything is rendered, that a rollout can go to `path`.

  Args:
    path: the output file: `.gif`, `.mp4` or `.png`.

  Returns:
    The lower-case extension of `path`.

  Raises:
    ValueError: for an unsupported extension, or a directory that does not
      exist or cannot be written; the message names the offending value.
  """
  if not isinstance(path, (str, os.PathLike)):
    raise ValueError(f'Output path must be a string, got {path!r}.')
  path = os.fspath(path)
  if os.path.isdir(path):
    raise ValueError(f'Output {path!r} is a directory; give a file in it, '
                     f'e.g. {os.path.join(path, "rollout.gif")!r}.')
  ext = os.path.splitext(path)[1].lower()
  if ext not in _FORMATS:
    raise ValueError(f'Unsupported output format {ext!r} for {path!r}; '
                     f'valid: {", ".join(_FORMATS)}.')
  directory = os.path.dirname(os.path.abspath(path))
  if not os.path.isdir(directory):
    what = ('is not a directory' if os.path.exists(directory)
            else 'does not exist')
    raise ValueError(f'Output directory {directory!r} {what} (for {path!r}); '
                     'create it first.')
  if not os.access(directory, os.W_OK | os.X_OK):
    raise ValueError(f'Output directory {directory!r} is not writable '
                     f'(for {path!r}).')
  return ext


def render_rollout(env, policy, num_steps=100, camera_id='fixed', height=240,
                   width=240):
  """Runs `policy` in `env` and returns the frames, [T, H, W, 3] uint8.

  The camera and sizes are checked before the environment is reset.

  Args:
    env: a `dm_env` environment with `.physics` (any `hetero_suite.load`).
    policy: a callable `policy(time_step, action_spec) -> action`: it gets
      the latest `dm_env.TimeStep` and the environment's action spec (a
      `dm_env.specs.BoundedArray`), and returns an action array of shape
      `action_spec.shape` within its bounds (e.g. `random_policy`).
    num_steps: number of control steps, so T = num_steps + 1 frames (the
      first right after reset); the rollout resets after an episode.
    camera_id: a camera name of the model, `fixed` (top-down) or `follow`
      (turns with the base link); `both`, the two side by side (W is then
      twice `width`); or a camera index.
    height: frame height in pixels.
    width: frame width in pixels, per camera.

  Returns:
    The frames, a uint8 array of shape [num_steps + 1, height, W, 3].

  Raises:
    ValueError: for an unknown camera (naming the valid ones), a policy that
      is not callable, or a non-positive size or negative `num_steps`.
  """
  checks.check_integer('num_steps', num_steps, 0)
  checks.check_integer('height', height, 1)
  checks.check_integer('width', width, 1)
  if not callable(policy):
    raise ValueError(f'policy must be a callable policy(time_step, '
                     f'action_spec) -> action, got {policy!r}.')
  cameras = resolve_cameras(env.physics, camera_id)

  def render():
    return np.concatenate(
        [env.physics.render(height, width, camera_id=camera)
         for camera in cameras], axis=1)

  action_spec = env.action_spec()
  time_step = env.reset()
  frames = [render()]
  for _ in range(num_steps):
    time_step = env.step(policy(time_step, action_spec))
    frames.append(render())
  return np.stack(frames)


def save_frames(frames, path, fps=25):
  """Writes frames to `path` (.gif, .mp4, or one frame to .png) atomically.

  Args:
    frames: uint8 frames [T, H, W, 3]; for a `.png`, one frame [H, W, 3]
      (or a stack of one).
    path: the output file; its directory must exist.
    fps: frames per second of a GIF or MP4.

  Raises:
    ValueError: if the extension is not .gif, .mp4 or .png, or a `.png` is
      given more than one frame.
  """
  ext = os.path.splitext(path)[1].lower()
  if ext not in _FORMATS:
    raise ValueError(f'Unsupported video format {ext!r} for {path!r}; '
                     f'valid: {", ".join(_FORMATS)}.')
  if ext in _STILL_FORMATS:
    frame = np.asarray(frames)
    if frame.ndim == 4 and len(frame) == 1:
      frame = frame[0]
    if frame.ndim != 3:
      raise ValueError(f'A {ext} holds one frame [H, W, 3]; got an array of '
                       f'shape {frame.shape} for {path!r}.')
    with atomic.atomic_open(path, 'wb') as f:
      imageio.imwrite(f, frame, format='PNG')
    return
  # imageio picks the writer from the extension, which the temporary file
  # keeps.
  with atomic.atomic_open(path, 'wb') as f:
    if ext == '.gif':
      imageio.mimsave(f, list(frames), format='GIF', duration=1000 / fps,
                      loop=0)
    else:  # Needs imageio-ffmpeg, which writes to a path, not a file object.
      imageio.mimsave(f.name, list(frames), format='FFMPEG', fps=fps)


def save_rollout(env, policy, path, num_steps=100, camera_id='fixed',
                 height=240, width=240, fps=25, frame=0):
  """Renders a rollout of `policy` in `env`; saves it as GIF, MP4 or PNG.

  The output path, camera and sizes are checked before anything is
  rendered, so that a bad one fails fast and writes nothing.

  Args:
    env: a `dm_env` environment with `.physics` (any `hetero_suite.load`).
    policy: a callable `policy(time_step, action_spec) -> action`: it gets
      the latest `dm_env.TimeStep` and the environment's action spec (a
      `dm_env.specs.BoundedArray`), and returns an action array of shape
      `action_spec.shape` within its bounds (e.g. `random_policy`).
    path: the output file: `.gif` or `.mp4` (the rollout), or `.png` (one
      still); its directory must exist.
    num_steps: control steps of a GIF or MP4 (ignored for a `.png`).
    camera_id: `fixed`, `follow`, `both` (the two side by side) or a camera
      index; see `render_rollout`.
    height: frame height in pixels.
    width: frame width in pixels, per camera.
    fps: frames per second of a GIF or MP4.
    frame: for a `.png`, the frame saved: 0 is right after reset, k the
      frame after k steps of `policy` (ignored for a GIF or MP4).

  Returns:
    The rendered frames, [T, H, W, 3] uint8; for a `.png`, T = frame + 1 and
    the last frame is the one saved.

  Raises:
    ValueError: for an unsupported extension, a missing or unwritable output
      directory, or an unknown camera (each naming the valid choices), or a
      bad size, step count or frame index.
  """
  ext = check_output(path)
  if ext in _STILL_FORMATS:
    checks.check_integer('frame', frame, 0)
    num_steps = frame
  frames = render_rollout(env, policy, num_steps, camera_id, height, width)
  save_frames(frames[-1:] if ext in _STILL_FORMATS else frames, path, fps)
  return frames


def main(argv):
  """Command line: renders a task with random actions."""
  del argv
  import hetero_suite  # pylint: disable=import-outside-toplevel
  ext = check_output(FLAGS.output)  # Before the model is even built.
  env = hetero_suite.load(FLAGS.domain, FLAGS.task,
                          task_kwargs={'random': FLAGS.seed})
  # A camera index comes in as a string, e.g. `--camera=1`.
  camera = FLAGS.camera
  if camera.lstrip('-').isdigit():
    camera = int(camera)
  policy = random_policy(np.random.RandomState(FLAGS.seed))
  save_rollout(env, policy, FLAGS.output, FLAGS.steps, camera, FLAGS.height,
               FLAGS.width, frame=FLAGS.frame)
  cameras = ', '.join(map(str, resolve_cameras(env.physics, camera)))
  what = (f'frame {FLAGS.frame}' if ext in _STILL_FORMATS
          else f'{FLAGS.steps} steps')
  print(f'Wrote {what} of {FLAGS.domain}/{FLAGS.task} (camera {cameras}) to '
        f'{FLAGS.output}')


if __name__ == '__main__':
  os.environ.setdefault('MUJOCO_GL', 'egl')
  # dm_control before absl parses the flags, so that its import-time INFO
  # lines stay out of the output (the package loads it on first use).
  import hetero_suite.registry  # noqa: F401  pylint: disable=unused-import
  from absl import app
  from absl import flags
  FLAGS = flags.FLAGS
  flags.DEFINE_string('domain', 'insert4', 'Domain, e.g. reacher4, insert4.')
  flags.DEFINE_string('task', 'g', 'Task (goal) name.')
  flags.DEFINE_string('output', 'rollout.gif',
                      'Output path: .gif or .mp4 (a rollout) or .png (a '
                      'still); its directory must exist.')
  flags.DEFINE_string('camera', 'fixed',
                      'Camera: fixed, follow, both (side by side) or an '
                      'index.')
  flags.DEFINE_integer('steps', 100, 'Control steps of a .gif or .mp4.')
  flags.DEFINE_integer('frame', 0,
                       'Frame of a .png: 0 is right after reset, k after k '
                       'steps of random actions.')
  flags.DEFINE_integer('height', 240, 'Frame height in pixels.')
  flags.DEFINE_integer('width', 240, 'Frame width in pixels, per camera.')
  flags.DEFINE_integer('seed', 0, 'Seed of the episode and the actions.')

  def _run(argv):
    try:
      main(argv)
    except ValueError as err:
      # One line, non-zero exit, no traceback.
      raise SystemExit(f'error: {err}') from None

  app.run(_run)

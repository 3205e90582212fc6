"""The main job: `python -m launch.run --config=configs/insert4.py`.

Kept thin on purpose (as the flax examples' main.py): flags, then one call
into `launch.sweep.run`. Every hyperparameter lives in the config; override
it with `--config.KEY=VALUE`.
"""

import os

from absl import app
from absl import flags
from ml_collections import config_flags

# The launcher renders nothing; EGL (headless) spares dm_control's import a
# failing probe of an X display. Set before dm_control is first imported.
os.environ.setdefault('MUJOCO_GL', 'egl')

# Imported before absl parses flags, so that the dm_control and MuJoCo
# import-time INFO lines stay out of the output.
from launch import sweep  # noqa: E402

_CONFIG = config_flags.DEFINE_config_file(
    'config', None, 'Experiment config file, e.g. configs/insert4.py.',
    lock_config=True)
_WORKDIR = flags.DEFINE_string(
    'workdir', None, 'Where runs, checkpoints and the report go (default: '
    'workdir/<config name>). Rerunning resumes.')
_LAUNCHER = flags.DEFINE_enum('launcher', 'local', ['local', 'ray'],
                              'Run jobs on local processes or on Ray.')
_RAY_ADDRESS = flags.DEFINE_string(
    'ray_address', None, 'Ray cluster address; default: a local Ray started '
    'for the run.')


def _one_line(err):
  lines = [line.strip() for line in str(err).splitlines() if line.strip()]
  return ' '.join(lines).strip('"')


def _parse_flags(argv):
  """absl's flag parsing, with bad flags or config keys as one line."""
  try:
    return flags.FLAGS(argv)
  except flags.Error as err:
    raise SystemExit(f'error: {_one_line(err)}') from None
  except (AttributeError, KeyError) as err:
    # ml_collections' error for an unknown key in --config.KEY=VALUE.
    raise SystemExit(f'error: unknown config key {_one_line(err)} (the '
                     'config file lists the valid keys)') from None
  except (TypeError, ValueError) as err:
    raise SystemExit(f'error: bad config override: {_one_line(err)}'
                     ) from None


def main(argv):
  if len(argv) > 1:
    raise SystemExit(f'error: unexpected arguments {argv[1:]}')
  try:
    config = _CONFIG.value
    _ = config.name  # Loading is lazy: this raises if the file failed.
  except OSError as err:  # A config file that is missing or fails to load.
    raise SystemExit(f'error: cannot load --config: {_one_line(err)}'
                     ) from None
  try:
    report = sweep.run(config, _WORKDIR.value, _LAUNCHER.value,
                       _RAY_ADDRESS.value)
  except ValueError as err:
    # One line, a non-zero exit, no traceback.
    raise SystemExit(f'error: {err}') from None
  print(f'report: {report}')
  print(f'plots: {os.path.join(os.path.dirname(report), "curves.png")}')


if __name__ == '__main__':
  flags.mark_flag_as_required('config')
  app.run(main, flags_parser=_parse_flags)

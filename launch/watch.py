r"""Watch a trained policy: one run of a sweep on its target, beside PPO's.

    MUJOCO_GL=egl python -m launch.watch WORKDIR [--target=insert4/g] \
        [--method=apgt_a0.5] [--run=median|best|SEED] [--output=FILE.gif]

Renders one episode of a trained run's deterministic policy (the mean
action, as `launch.evaluate`) on its target, side by side with PPO's run
of the same seed where the workdir has one (PPO on the method's network),
both on the same fresh episode (seeded apart from training, as
`agents.evaluate`). Each panel is titled with its method and seed, and
with the episode's outcome once it ends; a panel that ends first holds its
last frame, which is its own episode's (not the next one's).

- `--target`: default the workdir's first; `--method`: default the first
  method that is not PPO (PPO itself where it is the only one).
- `--run`: `median` (default: the run whose final learning success is the
  median of the job's), `best`, or a seed of the sweep.
- `--output`: `.gif` or `.mp4`; default
  `WORKDIR/watch/<target>__<method>__s<seed>.gif`.

The policy is read from the job's checkpoint (`checkpoints/<job>.pt`): every
shipped method is PPO underneath and restores into one
(`agents.evaluate.load_policy`); a plug-in, which may act its own way, is
built again from the job's record, with its sources, and restored
(`launch.sweep.watching.load_agent`). Bad values get one line before anything is rendered.
"""

import os
import sys

from absl import app
from absl import flags

os.environ.setdefault('MUJOCO_GL', 'egl')

# pylint: disable=wrong-import-position
from launch.sweep import watching  # noqa: E402
# pylint: enable=wrong-import-position

_TARGET = flags.DEFINE_string('target', None, 'Target; default the first.')
_METHOD = flags.DEFINE_string('method', None,
                              'Method; default the first that is not PPO.')
_RUN = flags.DEFINE_string('run', 'median', "'median', 'best' or a seed.")
_OUTPUT = flags.DEFINE_string('output', None, '.gif or .mp4; default '
                              'WORKDIR/watch/<target>__<method>__s<seed>.gif')
_CAMERA = flags.DEFINE_string('camera', 'fixed', "'fixed' or 'follow'.")
_SIZE = flags.DEFINE_integer('size', 240, 'Panel width and height, pixels.')


def main(argv):
  if len(argv) != 2:
    print('usage: python -m launch.watch WORKDIR [--target=...] '
          '[--method=...] [--run=median|best|SEED] [--output=FILE.gif]',
          file=sys.stderr)
    sys.exit(2)
  try:
    path = watching.watch(argv[1], _TARGET.value, _METHOD.value, _RUN.value,
                          _OUTPUT.value, _CAMERA.value, _SIZE.value)
  except ValueError as err:
    print(f'error: {err}', file=sys.stderr)
    sys.exit(1)
  print(path)


if __name__ == '__main__':
  app.run(main)

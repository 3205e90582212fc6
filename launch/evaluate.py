"""Deterministic evaluation of a sweep's trained policies.

    python -m launch.evaluate WORKDIR [--episodes=100] [--methods=ppo]

Loads every job checkpoint of WORKDIR (`checkpoints/<job>.pt`) and runs each
run's deterministic policy (the mean action) on fresh episodes of its
target, seeded apart from training and as long as the runs' own episodes
(`agents.evaluate`); every job's checkpoint restores into a PPO
(`agents.evaluate.load_policy`). Writes
`WORKDIR/evaluation.json` and `evaluation.md`: per target and method, each
run's success rate, their IQM and its 95% stratified-bootstrap interval.
This is how the transfer ladder's learnability witness is measured
(docs/ladder.md).
"""

import os
import sys

from absl import app
from absl import flags

os.environ.setdefault('MUJOCO_GL', 'egl')

# pylint: disable=wrong-import-position
from launch.sweep import evaluation  # noqa: E402
# pylint: enable=wrong-import-position

_EPISODES = flags.DEFINE_integer('episodes', 100,
                                 'Evaluation episodes per run.')
_METHODS = flags.DEFINE_list('methods', None,
                             'Methods to evaluate; default: all.')


def main(argv):
  if len(argv) != 2:
    raise SystemExit('usage: python -m launch.evaluate WORKDIR '
                     '[--episodes=100] [--methods=ppo,...]')
  workdir = argv[1]
  try:
    rows = evaluation.evaluate_workdir(workdir, _EPISODES.value,
                                       _METHODS.value)
  except (ValueError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  lines = evaluation.write(
      workdir, rows, _EPISODES.value,
      ' '.join(['python', '-m', 'launch.evaluate'] + sys.argv[1:]))
  print('\n'.join(lines))


if __name__ == '__main__':
  app.run(main)

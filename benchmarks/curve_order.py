"""How much the order of episodes biases a run's first phase (the jumpstart).

    python -m benchmarks.curve_order [--targets=reacher3/g,insert4/g]
        [--methods=ppo,apgt_a0.5] [--num_seeds=10] [--episodes=1000]

A run's log holds its episodes in the order in which they *end*. With 8
envs a run, the first to end are its quick episodes, its successes, so a
phase or curve read in that order starts too high. The records keep where
each episode began (`starts`, `envs`); this trains a short paper-protocol
sweep and prints, per (target, method), each run's first phase and first
5% read both ways, and their paired difference with a 95% bootstrap
interval over runs: the bias of the shipped jumpstarts, which were read in
the order of ends; and the last 5% by ends, by starts, and by starts
without the episodes that began after the budget cut off an env's
(recorded only if quick: the bias at the other end, which the stored
curves leave out). Not a speed benchmark: no reference is timed.
"""

import os
import sys
import tempfile

os.environ.setdefault('MUJOCO_GL', 'egl')

import numpy as np  # noqa: E402
from absl import app  # noqa: E402
from absl import flags  # noqa: E402

from configs import insert4  # noqa: E402
from launch.scoring import results as results_lib  # noqa: E402
from launch.sweep import driver  # noqa: E402

flags.DEFINE_list('targets', ['reacher3/g', 'insert4/g'], 'Targets.')
flags.DEFINE_list('methods', ['ppo', 'apgt_a0.5'], 'Methods.')
flags.DEFINE_integer('num_seeds', 10, 'Runs per (target, method).')
flags.DEFINE_integer('episodes', 1000, 'Episodes per run (the paper tier: '
                     '1000).')
flags.DEFINE_string('workdir', None, 'Where the sweep goes (default: a '
                    'temporary folder); rerun with it to reread.')


def _interval(x, reps=10_000, seed=0):
  """Mean of `x` [runs] with its 95% percentile bootstrap interval."""
  x = np.asarray(x, dtype=np.float64)
  rng = np.random.default_rng(seed)
  boot = x[rng.integers(0, len(x), (reps, len(x)))].mean(1)
  lo, hi = np.quantile(boot, [0.025, 0.975])
  return float(x.mean()), float(lo), float(hi)


def orders(group, parts):
  """[runs, parts] of a group's success by the order of ends (the log's),
  by the order of starts with every episode, and by starts without those
  that began after the budget cut off an env's episode (the curve new
  results store, `results.complete`)."""
  where = (group['starts'], group['envs'])
  return (results_lib.curve(group['success'], points=parts),
          results_lib.curve(group['success'], *where, points=parts),
          results_lib.curve(group['success'], *where, group['lengths'],
                            points=parts))


def main(_):
  config = insert4.get_config()
  config.targets = ','.join(flags.FLAGS.targets)
  config.methods = ','.join(flags.FLAGS.methods)
  config.num_seeds = flags.FLAGS.num_seeds
  config.episodes = flags.FLAGS.episodes
  workdir = flags.FLAGS.workdir or tempfile.mkdtemp(prefix='curve_order-')
  driver.run(config, workdir, command='benchmarks.curve_order')
  print(f'\n{config.protocol} protocol, {config.ppo.num_envs} envs a run, '
        f'{config.num_seeds} runs of {config.episodes} episodes; workdir '
        f'{workdir}')
  print('| target | method | first phase by ends | by starts | bias (ends - '
        'starts) [95% CI] | first 5% by ends | by starts | last 5% by ends | '
        'by starts, all | by starts, complete (stored) |')
  print('|---|---|---:|---:|---|---:|---:|---:|---:|---:|')
  for (target, method), g in sorted(results_lib.load_records(workdir).items()):
    phase_end, phase_start, _ = orders(g, results_lib.NUM_PHASES)
    point_end, point_start, point_kept = orders(g, results_lib.CURVE_POINTS)
    d, lo, hi = _interval(phase_end[:, 0] - phase_start[:, 0])
    print(f'| {target} | {method} | {phase_end[:, 0].mean():.3f} | '
          f'{phase_start[:, 0].mean():.3f} | {d:+.3f} [{lo:+.3f}, {hi:+.3f}]'
          f' | {point_end[:, 0].mean():.3f} | {point_start[:, 0].mean():.3f} |'
          f' {point_end[:, -1].mean():.3f} | {point_start[:, -1].mean():.3f} |'
          f' {point_kept[:, -1].mean():.3f} |')


if __name__ == '__main__':
  sys.exit(app.run(main))

"""Wall time per env step of the transfer agents against PPO, in one run.

    python -m benchmarks.transfer_overhead [--task=reacher3/g] [--num_seeds=20]

Trains PPO, `apgt` (alpha 0.5, the four reacher2 sources, K = 1024) and
`ptf` (the same sources) for the same number of updates on the same task,
20 batched seeds each, and prints seconds per 1000 env steps (summed over
the seeds) and the ratio to PPO (the goal: APGT at most 1.15x PPO).
A benchmark, never a test.
"""

import time

from absl import app
from absl import flags

import baselines
from benchmarks import common

_TASK = flags.DEFINE_string('task', 'reacher3/g', 'domain/task.')
_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 20, 'Batched runs.')
_UPDATES = flags.DEFINE_integer('updates', 4, 'PPO updates to time.')


def timed(method, task_id, num_seeds, updates, **kwargs):
  venv, agent, config = common.build(method, task_id, num_seeds, **kwargs)
  steps = updates * config.rollout_length
  start = time.perf_counter()
  common.train_steps(agent, venv, num_seeds, steps, config)
  elapsed = time.perf_counter() - start
  return elapsed / (steps * config.num_envs * num_seeds) * 1000


def main(argv):
  del argv
  sources = [(s, baselines.source_path(s)) for s in baselines.SOURCE_TASKS]
  rows = [('ppo', {}), ('apgt_a0.5', {'sources': sources, 'alpha': 0.5}),
          ('ptf', {'sources': sources})]
  results = {}
  for name, kwargs in rows:
    agent = name.split('_')[0]
    results[name] = timed(agent, _TASK.value, _NUM_SEEDS.value,
                          _UPDATES.value, **kwargs)
  print(f'task {_TASK.value}; {_NUM_SEEDS.value} seeds x 8 envs, '
        f'{_UPDATES.value} updates; 4 sources')
  print('| method | s per 1000 env steps | ratio to PPO |')
  print('|---|---:|---:|')
  for name, value in results.items():
    print(f'| {name} | {value:.4f} | {value / results["ppo"]:.2f}x |')


if __name__ == '__main__':
  app.run(main)

"""PPO's wall time with each architecture, as ratios to the MLP, one run.

    python -m benchmarks.architectures [--task=insert6/g] [--num_seeds=20] \
        [--updates=3] [--repeats=2]

Trains `num_seeds` batched runs of PPO (default `PPOConfig`, the ladder's
protocol aside) with `mlp`, `smp` and `transformer` on one task for
`updates` updates each (rollouts of 8 envs x 128 steps per run, then 10
epochs of 4 minibatches), interleaved `repeats` times so that a busy
machine slows all three alike; the best time of each. It prints the time
per update, split into acting (the policy and critic on each step's
observations), learning (the update) and the rest (stepping MuJoCo, the
loop), and the ratio of each total to the MLP's. The default task is the
ladder's longest arm (6 links), where the modular networks' loops over
links cost most. A benchmark, never a test.
"""

import time

from absl import app
from absl import flags

from benchmarks import common

_TASK = flags.DEFINE_string('task', 'insert6/g', 'domain/task.')
_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 20, 'Batched runs.')
_UPDATES = flags.DEFINE_integer('updates', 3, 'PPO updates to time.')
_REPEATS = flags.DEFINE_integer('repeats', 2, 'Interleaved repeats.')
ARCHITECTURES = ('mlp', 'smp', 'transformer')


def timed(architecture, task_id, num_seeds, updates):
  """(total, acting, learning) seconds of `updates` updates."""
  venv, agent, config = common.build('ppo', task_id, num_seeds,
                                     architecture=architecture)
  spent = {'act': 0.0, 'update': 0.0}

  def clocked(name, fn):
    def wrapper(*args, **kwargs):
      start = time.perf_counter()
      try:
        return fn(*args, **kwargs)
      finally:
        spent[name] += time.perf_counter() - start
    return wrapper

  agent.act = clocked('act', agent.act)
  agent.update = clocked('update', agent.update)
  start = time.perf_counter()
  common.train_steps(agent, venv, num_seeds, updates * config.rollout_length,
                     config)
  return time.perf_counter() - start, spent['act'], spent['update']


def main(argv):
  del argv
  best = {}
  for _ in range(_REPEATS.value):
    for arch in ARCHITECTURES:
      t = timed(arch, _TASK.value, _NUM_SEEDS.value, _UPDATES.value)
      if arch not in best or t[0] < best[arch][0]:
        best[arch] = t
  n = _UPDATES.value
  print(f'{_TASK.value}, {_NUM_SEEDS.value} runs, per update (best of '
        f'{_REPEATS.value}):')
  print('| architecture | total s | acting s | learning s | rest s | '
        'x mlp |')
  print('|---|---:|---:|---:|---:|---:|')
  for arch in ARCHITECTURES:
    total, act, update = best[arch]
    print(f'| {arch} | {total / n:.2f} | {act / n:.2f} | {update / n:.2f} | '
          f'{(total - act - update) / n:.2f} | '
          f'{total / best["mlp"][0]:.2f} |')


if __name__ == '__main__':
  app.run(main)

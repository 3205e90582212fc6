"""Trains the PPO source models of the paper's study into baselines/sources/.

    python -m baselines.train_sources [--episodes=1500] [--num_seeds=4]

For each source task (reacher2 G1-G4, Sec. IV-B) it trains `num_seeds` PPO
runs with the default `PPOConfig`, evaluates every run's deterministic policy
on 100 fresh episodes, keeps the best run, and writes
`baselines/sources/reacher2_<goal>.pt` (a one-run checkpoint: actor, critic,
observation normaliser, state names, config, versions) and
`baselines/sources/sources.json` (measured success, command, seeds).
"""

import json
import os
import sys
import time

from absl import app
from absl import flags
import numpy as np

import agents
import hetero_suite
from agents import loop
from agents.evaluate import evaluate
from hetero_suite import atomic

SOURCE_TASKS = ('reacher2/G1', 'reacher2/G2', 'reacher2/G3', 'reacher2/G4')
SOURCES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                           'sources')

_EPISODES = flags.DEFINE_integer('episodes', 1500,
                                 'Learning episodes per run.')
_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 4, 'Runs per source task.')
_OUT = flags.DEFINE_string('out', SOURCES_DIR, 'Output directory.')
_TASKS = flags.DEFINE_list('tasks', list(SOURCE_TASKS), 'Source tasks.')


def source_path(task_id, directory=SOURCES_DIR):
  """Where the source model of `task_id` lives."""
  return os.path.join(directory, task_id.replace('/', '_') + '.pt')


def train_source(task_id, episodes, num_seeds, out_dir):
  """Trains, evaluates and saves one source model; returns its record."""
  domain, task = task_id.split('/')
  config = agents.PPOConfig()
  seeds = list(range(num_seeds))
  venv = hetero_suite.VectorEnv.for_seeds(domain, task, seeds,
                                          config.num_envs)
  info = agents.TaskInfo(task_id, venv.state_spec.names,
                         venv.action_spec.names)
  agent = agents.make('ppo', info, seeds, config)
  start = time.time()
  log = loop.train(agent, venv, num_seeds, episodes)
  success, returns = evaluate(agent, task_id)
  best = int(np.argmax(success + 1e-6 * returns))
  path = source_path(task_id, out_dir)
  agent.save(path, seed_indices=[best])
  return {
      'task': task_id,
      'file': os.path.basename(path),
      'seed': seeds[best],
      'eval_success': float(success[best]),
      'eval_return': float(returns[best]),
      'eval_success_all_runs': [float(s) for s in success],
      'train_success_last_100': float(log.success[best, -100:].mean()),
      'episodes': episodes,
      'env_steps': int(log.env_steps[best]),
      'wall_seconds': round(time.time() - start, 1),
  }


def main(argv):
  del argv
  os.makedirs(_OUT.value, exist_ok=True)
  index_path = os.path.join(_OUT.value, 'sources.json')
  records = {}
  if os.path.exists(index_path):
    with open(index_path) as f:
      records = {r['task']: r for r in json.load(f)['sources']}
  for task_id in _TASKS.value:
    record = train_source(task_id, _EPISODES.value, _NUM_SEEDS.value,
                          _OUT.value)
    records[task_id] = record
    print(json.dumps(record), flush=True)
    with atomic.atomic_open(index_path, 'w') as f:
      json.dump({'command': 'python -m baselines.train_sources ' +
                            ' '.join(sys.argv[1:]),
                 'sources': [records[t] for t in sorted(records)]}, f,
                indent=1)


if __name__ == '__main__':
  app.run(main)

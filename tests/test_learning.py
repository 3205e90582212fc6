"""Learning checks: PPO solves reacher3/g, and the shipped sources work."""

import json
import os

import numpy as np
import pytest

import agents
import hetero_suite
from agents import checkpoint
from agents import loop
from agents.evaluate import evaluate
import baselines


def test_ppo_learns_reacher3_g():
  """Four runs, 600 episodes each (about 10 s): >= 0.9 success at the end."""
  seeds = [0, 1, 2, 3]
  config = agents.PPOConfig()
  venv = hetero_suite.VectorEnv.for_seeds('reacher3', 'g', seeds,
                                          config.num_envs)
  info = agents.TaskInfo('reacher3/g', venv.state_spec.names,
                         venv.action_spec.names)
  agent = agents.make('ppo', info, seeds, config)
  log = loop.train(agent, venv, len(seeds), episodes=600)
  assert log.success[:, :100].mean() < 0.6        # It starts poor...
  assert log.success[:, -100:].mean() >= 0.9      # ...and learns.
  assert log.returns[:, -100:].mean() > log.returns[:, :100].mean() + 20


@pytest.mark.parametrize('task_id', baselines.SOURCE_TASKS)
def test_shipped_source_models(task_id):
  path = baselines.source_path(task_id)
  payload = checkpoint.load(path)
  domain, task = task_id.split('/')
  env = hetero_suite.load(domain, task)
  checkpoint.check_fits(path, payload, hetero_suite.state_spec(env).names,
                        hetero_suite.action_spec(env).names)
  info = agents.TaskInfo(task_id, tuple(payload['state_names']),
                         tuple(payload['action_names']))
  agent = agents.make('ppo', info, payload['seeds'], payload['config'])
  agent.restore(path)
  success, _ = evaluate(agent, task_id, episodes=20, seed=77)
  assert success[0] >= 0.95
  with open(os.path.join(baselines.SOURCES_DIR, 'sources.json')) as f:
    record = {r['task']: r for r in json.load(f)['sources']}[task_id]
  assert record['eval_success'] >= 0.95
  assert np.isfinite(record['eval_return'])

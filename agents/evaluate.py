"""Evaluation of trained runs: deterministic episodes on fresh seeds."""

import numpy as np

import hetero_suite
from agents import checkpoint
from agents import core
from agents.ppo import PPO


def load_policy(path):
  """A checkpoint's runs as a PPO agent to act with, and its payload.

  Every method here is PPO underneath (APGT and PTF change how PPO learns,
  not what it acts with), so any job's checkpoint restores into a PPO.
  """
  payload = checkpoint.load(path)
  info = core.TaskInfo(payload['task_id'], tuple(payload['state_names']),
                       tuple(payload['action_names']))
  agent = PPO(info, payload['seeds'], payload['config'])
  agent.restore(path)
  return agent, payload


def evaluate(agent, task_id, episodes=100, envs_per_seed=10, seed=10_000,
             time_limit=None):
  """Success rate and mean return of every run's deterministic policy.

  Args:
    agent: an agent with `act(obs, deterministic=True)` and `num_seeds`.
    task_id: `domain/task`.
    episodes: evaluation episodes per run (a multiple of `envs_per_seed`).
    envs_per_seed: sub-envs per run.
    seed: offset of the evaluation envs' seeds: run k is evaluated on envs
      seeded from `seed + agent.seeds[k]`, whichever batch it is in.
    time_limit: episode length in seconds (default: the task's).

  Returns:
    (success [R], mean_return [R]).
  """
  domain, task = task_id.split('/')
  runs = agent.num_seeds
  task_kwargs = {} if time_limit is None else {'time_limit': time_limit}
  venv = hetero_suite.VectorEnv.for_seeds(
      domain, task, [seed + s for s in agent.seeds], envs_per_seed,
      task_kwargs=task_kwargs)
  per_env = -(-episodes // envs_per_seed)
  counts = np.zeros((runs, envs_per_seed), dtype=np.int64)
  success = np.zeros((runs, envs_per_seed))
  returns = np.zeros((runs, envs_per_seed))
  obs = venv.reset().reshape(runs, envs_per_seed, -1)
  while (counts < per_env).any():
    actions = agent.act(obs, deterministic=True)
    obs, _, terminated, truncated, info = venv.step(
        actions.reshape(venv.num_envs, -1))
    obs = obs.reshape(runs, envs_per_seed, -1)
    done = (terminated | truncated).reshape(runs, envs_per_seed)
    take = done & (counts < per_env)
    success += take * info['success'].reshape(runs, envs_per_seed)
    returns += take * info['episode_return'].reshape(runs, envs_per_seed)
    counts += take
  total = counts.sum(1)
  return success.sum(1) / total, returns.sum(1) / total

"""Shared set-up of the agent benchmarks: an agent on a seed-batched task."""

import agents
import hetero_suite
from agents import loop


def build(method, task_id, num_seeds, architecture=None, **kwargs):
  """(venv, agent, config) for `num_seeds` runs of `method` on `task_id`."""
  domain, task = task_id.split('/')
  config = agents.PPOConfig(**({} if architecture is None else
                              {"architecture": architecture}))
  venv = hetero_suite.VectorEnv.for_seeds(domain, task, range(num_seeds),
                                          config.num_envs)
  info = agents.TaskInfo(task_id, venv.state_spec.names,
                         venv.action_spec.names)
  return venv, agents.make(method, info, range(num_seeds), config,
                           **kwargs), config


def train_steps(agent, venv, num_seeds, steps, config):
  """Trains for `steps` control steps of every env."""
  # More episodes than can end in `steps`: the step cap ends the run.
  loop.train(agent, venv, num_seeds, episodes=steps * config.num_envs,
             max_env_steps=steps)

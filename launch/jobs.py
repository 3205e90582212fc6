"""One job: a method trained on a target for a block of seeds, in one process.

`run_job` is what a local worker process or a Ray task executes. It returns
the job's record (every run's learning episodes and, for transfer agents,
every update's selected source) and the job's checkpoint as bytes; the
driver writes both atomically, so a job is either recorded whole or redone
on resume. Runs are deterministic given their seeds.
"""

import json
import os
import tempfile
import time

import numpy as np
import torch

import agents
import baselines
import hetero_suite
from agents import loop
from launch import methods as methods_lib


def source_list(config):
  return [s.strip() for s in config['sources'].split(',') if s.strip()]


def make_agent(job, config, info):
  """Builds the agent of `job.method` for `info`, one run per seed."""
  method = methods_lib.parse(job.method)
  kwargs = dict(method.kwargs)
  if method.uses_sources:
    kwargs['sources'] = [(s, baselines.source_path(s, config['sources_dir']))
                         for s in source_list(config)]
    kwargs['options'] = dict(config.get(method.agent, {}))
  return agents.make(method.agent, info, job.seeds, dict(config['ppo']),
                     **kwargs)


def _checkpoint_bytes(agent):
  with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, 'agent.pt')
    agent.save(path)
    with open(path, 'rb') as f:
      return f.read()


def run_job(job, config, metrics_path=None, progress=None, num_threads=None):
  """Trains `job` and returns `(record, checkpoint_bytes)`.

  Args:
    job: a `launch.experiment.Job`.
    config: the experiment config as a plain dict.
    metrics_path: optional JSON-lines file; one line per update is appended
      while training (the file starts afresh: a redone job starts over).
    progress: optional queue; gets `(job.key, episodes, successes)` as
      learning episodes end.
    num_threads: optional torch intra-op threads (1 when workers share the
      cores).
  """
  if num_threads:
    torch.set_num_threads(num_threads)
  start = time.time()
  domain, task = job.target.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(
      domain, task, job.seeds, config['ppo']['num_envs'],
      task_kwargs={'time_limit': config['time_limit']})
  info = agents.TaskInfo(job.target, venv.state_spec.names,
                         venv.action_spec.names)
  agent = make_agent(job, config, info)
  # Per update: each run's episodes so far and, for transfer agents, how
  # often it chose each source since the last update (one-hot for APGT's
  # one selection per update, option-choice counts for PTF).
  updates = {'episodes_done': [], 'selection': []}
  metrics_file = None
  if metrics_path:
    metrics_file = open(metrics_path, 'w')  # pylint: disable=consider-using-with

  def on_update(metrics, episodes_done):
    updates['episodes_done'].append(episodes_done.tolist())
    counts = None
    if 'selection/counts' in metrics:
      counts = np.asarray(metrics['selection/counts']).astype(int)
    elif 'selection/source' in metrics:
      selected = np.asarray(metrics['selection/source']).astype(int)
      counts = np.zeros((len(selected), len(source_list(config))), int)
      counts[np.arange(len(selected)), selected] = 1
    if counts is not None:
      # A run that has its episodes is frozen: its choices no longer count.
      counts[episodes_done >= config['episodes']] = 0
      updates['selection'].append(counts.tolist())
    if metrics_file is not None:
      line = {'update': len(updates['episodes_done']),
              'episodes_done': episodes_done.tolist()}
      line.update({k: np.round(np.asarray(v, dtype=float), 5).tolist()
                   for k, v in metrics.items() if k != 'selection/counts'})
      metrics_file.write(json.dumps(line) + '\n')
      metrics_file.flush()

  def on_episodes(runs, returns, success):
    del returns
    progress.put((job.key, len(runs), int(success.sum())))

  try:
    log = loop.train(agent, venv, len(job.seeds), config['episodes'],
                     on_update=on_update,
                     on_episodes=on_episodes if progress is not None else None)
  finally:
    if metrics_file is not None:
      metrics_file.close()
  record = {
      'target': job.target,
      'method': job.method,
      'seeds': list(job.seeds),
      'episodes': config['episodes'],
      'returns': np.round(log.returns, 4).tolist(),
      'success': log.success.astype(int).tolist(),
      'lengths': log.lengths.tolist(),
      'env_steps': log.env_steps.tolist(),
      'updates': updates,
      'sources': source_list(config),
      'wall_seconds': round(time.time() - start, 1),
  }
  return record, _checkpoint_bytes(agent)

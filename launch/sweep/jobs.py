"""One job: a method trained on a target for a block of seeds, in one process.

`run_job` is what a local worker process or a Ray task executes. It returns
the job's record (every run's learning episodes and, for transfer agents,
every update's selected source) and the job's checkpoint as bytes; the
driver writes both atomically, so a job is either recorded whole or, on
resume, continued from its last mid-job checkpoint (`launch.sweep.resume`,
written by the job itself) or redone. Runs are deterministic given their seeds, bit for bit on one
machine (`launch.sweep.machine`: the record holds its CPU and versions).
"""

import json
import os
import tempfile
import time

import numpy as np
import torch

import agents
import hetero_suite
from agents import loop
from agents.sources import SourceModel
from launch.scoring import shipped
from launch.scoring import names as names_lib
from launch.sweep import code_version as code_version_lib
from launch.sweep import machine as machine_lib
from launch.sweep import methods as methods_lib
from launch.sweep import resume
from launch.sweep import tensorboard_log


def code_version(job=None, config=None):
  """The code a run was trained with (`launch.sweep.code_version`): the
  checkout's commit and a digest of its changes, or the installed
  version and a digest of its files, and with a `job`, a digest of the
  plug-in modules its method and network import."""
  paths = []
  if job is not None:
    paths += names_lib.split(job.method)
    if config is not None:
      paths.append((config.get('ppo') or {}).get('architecture') or '')
  return code_version_lib.code_version(code_version_lib.module_files(paths))


def make_agent(job, config, info):
  """Builds the agent of `job`'s method for `info`, one run per seed.

  As the factory contract of `agents/core.py`: PPO's config always; the
  job's source models if the factory takes `sources`; the method's config
  section as `options` if it takes `options`.

  Args:
    job: a `launch.sweep.experiment.Job`.
    config: the experiment config as a plain dict.
    info: the target's `agents.TaskInfo`.

  Raises:
    ValueError: for a bad option, a source that does not fit the target, a
      source model changed since the sweep started, or options set for an
      agent that takes none.
  """
  method = methods_lib.parse(job.method)
  factory = method.factory
  kwargs = dict(method.kwargs)
  if agents.core.accepts(factory, 'sources'):
    kwargs['sources'] = [
        SourceModel(source_id, path, info.state_names, info.action_names)
        for source_id, path in job.sources]
  recorded = config.get('source_sha256') or {}
  for model in kwargs.get('sources', ()):
    if model.source_id in recorded and model.sha256 != recorded[
        model.source_id]:
      raise ValueError(f'Source model {model.path} changed since the sweep '
                       'started (SHA-256 differs from config.json).')
  if agents.core.accepts(factory, 'pretrained_dir'):
    # The shipped pretrained models (the modular family): passed down, so
    # that agents never reach up into baselines/.
    kwargs['pretrained_dir'] = shipped.PRETRAINED_DIR
  options = dict(config.get(method.options_key) or {}) if (
      method.options_key) else {}
  if agents.core.accepts(factory, 'options'):
    kwargs['options'] = options
  elif options:
    raise ValueError(f'Agent {method.agent!r} takes no options, but '
                     f'config.{method.options_key} sets {sorted(options)}.')
  ppo = dict(config['ppo'])
  # The network is the method's, as its name says (`apgt_a0.5@smp`): the
  # sweep's `ppo.architecture` named it when the name was resolved.
  ppo['architecture'] = method.network
  return factory(info, tuple(job.seeds), ppo, **kwargs)


def _pretrained_record(agent):
  """{'pretrained_sha256': {file name: SHA-256}} of the pretrained model
  `agent` read (hashed when it read it), or {} for an agent that read none."""
  path = getattr(agent, 'pretrained_path', None)
  if not path:
    return {}
  return {'pretrained_sha256': {os.path.basename(path):
                                agent.pretrained_sha256}}


def _checkpoint_bytes(agent):
  with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, 'agent.pt')
    agent.save(path)
    with open(path, 'rb') as f:
      return f.read()


def _board_counters(updates, config):
  """A TensorBoard writer's counters for a job resumed with the key that
  its checkpoint was written without: each run's episodes and learning
  updates so far, from the per-update records (on the segments loop, an
  update of some runs only counts for all that had episodes to go)."""
  done = np.asarray(updates['episodes_done'], dtype=np.int64).reshape(
      len(updates['episodes_done']), -1)
  return {'episodes': done[-1] if len(done) else 0,
          'updates': (done < config['episodes']).sum(0) if len(done) else 0}


def _tensorboard_writer(job, config, metrics_path, counters, checkpointed):
  """The job's TensorBoard writer (`launch.sweep.tensorboard_log`), or None.

  The events go to the workdir, which a job knows by its metrics file
  (`<workdir>/metrics/<job>.jsonl`, `launch.sweep.workdir.metrics_path`); a
  job without one (a Ray task) writes none, and a sweep refuses the key
  with Ray before it starts. A job resumed from a checkpoint keeps its
  runs' events up to it (`counters`, the writer's at the checkpoint); any
  other start removes the events of an earlier, interrupted try, whatever
  the key says: the runs start over. A checkpointed job's writer writes
  its events at each checkpoint (`checkpointed`), so that those on disk
  never run past the checkpoint that a stop resumes from.
  """
  if not metrics_path:
    return None
  workdir = resume.workdir_of(metrics_path)
  if not config.get('tensorboard'):
    tensorboard_log.clear_runs(workdir, job)
    return None
  return tensorboard_log.JobWriter(
      workdir, job, config['episodes'], config.get('budget_unit', 'episodes'),
      counters=counters,
      flush_seconds=(float('inf') if checkpointed else
                     tensorboard_log.FLUSH_SECONDS))


def run_job(job, config, metrics_path=None, progress=None, num_threads=None,
            store=None):
  """Trains `job` and returns `(record, checkpoint_bytes)`.

  Args:
    job: a `launch.sweep.experiment.Job`.
    config: the experiment config as a plain dict.
    metrics_path: optional JSON-lines file; one line per update is appended
      while training (the file starts afresh where the job starts over, and
      keeps the lines up to the checkpoint where it resumes). It names the
      workdir, where, with `config['tensorboard']`, the runs' TensorBoard
      events go (`tensorboard/`); without it the job writes none (a Ray
      task).
    progress: optional queue; gets `(job.key, 0, 0, 0)` as training
      starts and `(job.key, episodes, successes, steps)` as learning
      episodes end (steps: their control steps, None where unknown).
    num_threads: optional torch intra-op threads (1 when workers share the
      cores).
    store: where the job's mid-job checkpoints go, every
      `config['checkpoint_seconds']` (`launch.sweep.resume`), and where it
      resumes from; None: it writes none.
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
  source_ids = [source_id for source_id, _ in job.sources]
  # Per update: each run's episodes so far and, for transfer agents, how
  # often it chose each source since the last update (one-hot for APGT's
  # one selection per update, option-choice counts for PTF).
  updates = {'episodes_done': [], 'selection': []}
  # Learning episodes and successes so far, for the stop message.
  tally = {'episodes': 0, 'successes': 0, 'steps': 0}
  checkpoints = resume.Checkpoints.of(job, config, store, agent, venv,
                                      code_version(job, config))
  saved = checkpoints.restore() if checkpoints else None
  resumed_from = 0
  if saved is not None:
    updates, tally = saved['updates'], saved['tally']
    start -= saved['wall_seconds']
    resumed_from = int(tally['episodes'])
  counters = saved and (saved['board'] or _board_counters(updates, config))
  board = _tensorboard_writer(job, config, metrics_path, counters,
                              checkpoints is not None)
  metrics_file = None
  if metrics_path:
    # A resumed job keeps the lines of the updates before its checkpoint
    # (one per update), and drops those of the updates after it.
    metrics_file = resume.open_metrics(
        metrics_path, len(updates['episodes_done']) if saved else None)

  def on_update(metrics, episodes_done):
    updates['episodes_done'].append(episodes_done.tolist())
    counts = None
    if 'selection/counts' in metrics:
      counts = np.asarray(metrics['selection/counts']).astype(int)
    elif 'selection/source' in metrics:
      selected = np.asarray(metrics['selection/source']).astype(int)
      counts = np.zeros((len(selected), len(source_ids)), int)
      counts[np.arange(len(selected)), selected] = 1
    if counts is not None:
      # A run that has its episodes is frozen: its choices no longer count;
      # on the segments loop, neither do those of runs that did not update.
      counts[episodes_done >= config['episodes']] = 0
      if 'updated' in metrics:
        counts[np.asarray(metrics['updated']) == 0] = 0
      updates['selection'].append(counts.tolist())
    if metrics_file is not None:
      line = {'update': len(updates['episodes_done']),
              'episodes_done': episodes_done.tolist()}
      line.update({k: np.round(np.asarray(v, dtype=float), 5).tolist()
                   for k, v in metrics.items() if k != 'selection/counts'})
      metrics_file.write(json.dumps(line) + '\n')
      metrics_file.flush()
    if board is not None:
      board.update(metrics, episodes_done)

  def on_episodes(runs, returns, success, lengths=None):
    steps = None if lengths is None else int(lengths.sum())
    tally['episodes'] += len(runs)
    tally['successes'] += int(success.sum())
    # The steps so far, for a resumed job's ETA: None once one event's are
    # unknown (and in a checkpoint from before they were kept).
    tally['steps'] = (None if steps is None or tally.get('steps') is None
                      else tally['steps'] + steps)
    if board is not None:
      board.episodes(runs, returns, success)
    if progress is not None:
      progress.put((job.key, len(runs), int(success.sum()), steps))

  def on_checkpoint(loop_state):
    if checkpoints.due():
      if board is not None:
        board.flush()  # The curves on disk end where the checkpoint does.
      checkpoints.write(loop_state, {
          'updates': updates, 'tally': tally,
          'wall_seconds': round(time.time() - start, 1),
          'board': board.counters() if board is not None else None})

  if progress is not None:
    # A job's rate runs from its start, not its worker's.
    progress.put((job.key, 0, 0, 0))
    if saved is not None:
      progress.put((job.key, tally['episodes'], tally['successes'],
                    tally.get('steps')))
  try:
    log = loop.train(agent, venv, len(job.seeds), config['episodes'],
                     on_update=on_update, on_episodes=on_episodes,
                     budget_unit=config.get('budget_unit', 'episodes'),
                     on_checkpoint=on_checkpoint if checkpoints else None,
                     resume=saved and saved['loop'])
  finally:
    try:
      if metrics_file is not None:
        metrics_file.close()
    finally:
      if board is not None:
        board.close()  # Writes what it still buffers.
  # The models this job's agent read (none for PPO), by SHA-256.
  read = source_ids if methods_lib.parse(job.method).uses_sources else []
  record = {
      'target': job.target,
      'method': job.method,
      'seeds': list(job.seeds),
      'episodes': config['episodes'],
      'returns': np.round(log.returns, 4).tolist(),
      'success': log.success.astype(int).tolist(),
      'lengths': log.lengths.tolist(),
      # Where each episode began (loop step, env): the curves' order
      # (`launch.scoring.results.curve`); not hashed by benchmarks.sweep_hash.
      'starts': log.starts.tolist(),
      'envs': log.envs.tolist(),
      'env_steps': log.env_steps.tolist(),
      'updates': updates,
      # The learning episodes the job restored from its checkpoint (0 for
      # a job that started afresh): a rerun says, and its tests check,
      # that it resumed rather than restarted. Not hashed.
      'resumed_from_episode': resumed_from,
      'protocol': config.get('protocol'),
      'budget_unit': config.get('budget_unit', 'episodes'),
      'sources': source_ids,
      'source_sha256': {s: h for s, h in (
          config.get('source_sha256') or {}).items() if s in read},
      # A pretrained network the agent started from (the modular family's
      # `pretrained_path`), by file name and SHA-256; absent for the others.
      **_pretrained_record(agent),
      'command': config.get('command'),
      'commit': code_version(job, config),
      # What its bits depend on beyond code, config and seeds (the CPU's
      # instruction set picks the float32 kernels): a rerun elsewhere is
      # judged statistically (`launch.reproduce`).
      'machine': machine_lib.info(),
      'wall_seconds': round(time.time() - start, 1),
  }
  return record, _checkpoint_bytes(agent)

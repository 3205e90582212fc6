"""Resumable sweeps of seeds and methods, on this machine or on Ray.

Workdir layout:
    config.json               the experiment's config (one that would change
                              a run's numbers is refused; more targets,
                              methods or seeds extend the sweep)
    runs/<job>.json           one completed job: every run's learning
                              episodes (written atomically on completion)
    checkpoints/<job>.pt      the job's final models
    metrics/<job>.jsonl       per-update metrics, appended while training
    report.md, report.json, curves.png, selection.png   (launch.report)

A run (target, method, seed) is done when some `runs/*.json` holds it;
rerunning the same command skips done runs and trains the rest, with the
same numbers as an uninterrupted sweep (runs are deterministic given their
seeds, and independent of the runs they are batched with).
"""

import concurrent.futures
import glob
import json
import math
import multiprocessing
import os
import time

from absl import logging
import tqdm

from hetero_suite import atomic
from launch import experiment as experiment_lib
from launch import jobs as jobs_lib
from launch import report as report_lib


def _plain(config):
  return json.loads(config.to_json_best_effort()) if hasattr(
      config, 'to_json_best_effort') else dict(config)


def _result_config(plain):
  return {k: v for k, v in plain.items()
          if k not in experiment_lib.EXECUTION_KEYS}


def prepare_workdir(workdir, plain):
  """Creates `workdir`, or checks that it holds the same config.

  Raises:
    ValueError: if it is not writable or holds a different config.
  """
  try:
    for sub in ('runs', 'checkpoints', 'metrics'):
      os.makedirs(os.path.join(workdir, sub), exist_ok=True)
    probe = os.path.join(workdir, '.write-test')
    with atomic.atomic_open(probe, 'w') as f:
      f.write('ok')
    os.remove(probe)
  except OSError as err:
    raise ValueError(f'Workdir {workdir!r} is not writable: '
                     f'{err.strerror or err}.') from None
  path = os.path.join(workdir, 'config.json')
  if os.path.exists(path):
    with open(path) as f:
      stored = json.load(f)
    old, new = _result_config(stored), _result_config(plain)
    if old != new:
      keys = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
      raise ValueError(
          f'Workdir {workdir!r} holds a different config (differs in: '
          f'{", ".join(keys)}); use another --workdir or the same config.')
  with atomic.atomic_open(path, 'w') as f:
    json.dump(plain, f, indent=1, sort_keys=True)


def completed_runs(workdir):
  """{(target, method, seed)} of every recorded run."""
  done = set()
  for path in glob.glob(os.path.join(workdir, 'runs', '*.json')):
    with open(path) as f:
      record = json.load(f)
    done.update((record['target'], record['method'], s)
                for s in record['seeds'])
  return done


def pending_jobs(experiment, workdir):
  """The jobs that train every run not yet recorded.

  With `seeds_per_job` 0, a (target, method) pair's pending seeds are split
  so that all `num_workers` workers have work when pairs are few.
  """
  config = experiment.config
  done = completed_runs(workdir)
  pairs = [(t, m.name) for t in experiment.targets for m in experiment.methods]
  per_job = config.seeds_per_job or math.ceil(
      config.num_seeds / max(1, config.num_workers // len(pairs)))
  jobs = []
  for target, method in pairs:
    seeds = [s for s in experiment.seeds if (target, method, s) not in done]
    jobs.extend(experiment_lib.Job(target, method, tuple(seeds[i:i + per_job]))
                for i in range(0, len(seeds), per_job))
  return jobs


def _write_result(workdir, job, record, checkpoint):
  with atomic.atomic_open(
      os.path.join(workdir, 'checkpoints', job.key + '.pt'), 'wb') as f:
    f.write(checkpoint)
  # The record last: a run counts as done only once its files are whole.
  with atomic.atomic_open(os.path.join(workdir, 'runs', job.key + '.json'),
                          'w') as f:
    json.dump(record, f)


class _Progress:
  """A progress bar over learning episodes with the live success rate."""

  def __init__(self, total):
    self.bar = tqdm.tqdm(total=total, unit='ep', dynamic_ncols=True,
                         desc='episodes')
    self.recent = []

  def add(self, episodes, successes):
    self.bar.update(episodes)
    self.recent.append((episodes, successes))
    self.recent = self.recent[-50:]
    n = sum(e for e, _ in self.recent)
    if n:
      self.bar.set_postfix(success=f'{sum(s for _, s in self.recent) / n:.2f}')

  def close(self):
    self.bar.close()


class _DirectQueue:
  """The progress queue of in-process jobs."""

  def __init__(self, progress):
    self._progress = progress

  def put(self, item):
    _, episodes, successes = item
    self._progress.add(episodes, successes)


def _run_local(experiment, workdir, jobs, plain, progress):
  workers = min(experiment.config.num_workers, len(jobs))
  if workers == 1:  # In this process: no start-up cost, easy to debug.
    for job in jobs:
      record, checkpoint = jobs_lib.run_job(
          job, plain, os.path.join(workdir, 'metrics', job.key + '.jsonl'),
          _DirectQueue(progress))
      _write_result(workdir, job, record, checkpoint)
      logging.info('Finished %s in %.0f s.', job.key, record['wall_seconds'])
    return
  context = multiprocessing.get_context('spawn')
  with context.Manager() as manager:
    queue = manager.Queue()
    with concurrent.futures.ProcessPoolExecutor(
        workers, mp_context=context) as pool:
      futures = {
          pool.submit(jobs_lib.run_job, job, plain,
                      os.path.join(workdir, 'metrics', job.key + '.jsonl'),
                      queue, 1): job  # One torch thread per worker.
          for job in jobs}
      pending = set(futures)
      try:
        while pending:
          finished, pending = concurrent.futures.wait(
              pending, timeout=0.25,
              return_when=concurrent.futures.FIRST_COMPLETED)
          while not queue.empty():
            _, episodes, successes = queue.get()
            progress.add(episodes, successes)
          for future in finished:
            job = futures[future]
            record, checkpoint = future.result()
            _write_result(workdir, job, record, checkpoint)
            logging.info('Finished %s in %.0f s.', job.key,
                         record['wall_seconds'])
      except BaseException:
        for future in pending:
          future.cancel()
        raise


def _run_ray(experiment, workdir, jobs, plain, progress, ray_address):
  try:
    import ray  # pylint: disable=import-outside-toplevel
  except ImportError:
    raise ValueError("--launcher=ray needs Ray: pip install -e '.[ray]'"
                     ) from None
  started_here = not ray.is_initialized()
  if started_here:
    if ray_address:
      ray.init(address=ray_address, log_to_driver=False)
    else:
      ray.init(num_cpus=experiment.config.num_workers,
               include_dashboard=False, log_to_driver=False)
  try:
    remote = ray.remote(num_cpus=1)(jobs_lib.run_job)
    refs = {remote.remote(job, plain, None, None, 1): job for job in jobs}
    pending = list(refs)
    while pending:
      finished, pending = ray.wait(pending, num_returns=1)
      job = refs[finished[0]]
      record, checkpoint = ray.get(finished[0])
      _write_result(workdir, job, record, checkpoint)
      progress.add(len(job.seeds) * record['episodes'],
                   int(sum(map(sum, record['success']))))
      logging.info('Finished %s on Ray in %.0f s.', job.key,
                   record['wall_seconds'])
  finally:
    if started_here:
      ray.shutdown()


def run(config, workdir=None, launcher='local', ray_address=None):
  """Runs (or resumes) the sweep of `config` and writes the report.

  Returns:
    The path of `report.md`.

  Raises:
    ValueError: for a bad config, workdir or launcher.
  """
  experiment = experiment_lib.build(config)
  if launcher not in ('local', 'ray'):
    raise ValueError(f"Unknown launcher {launcher!r}; valid: local, ray.")
  workdir = workdir or os.path.join('workdir', config.name)
  plain = _plain(config)
  prepare_workdir(workdir, plain)
  jobs = pending_jobs(experiment, workdir)
  done = len(experiment.seeds) * len(experiment.targets) * len(
      experiment.methods) - sum(len(j.seeds) for j in jobs)
  print(f'{experiment.config.name}: {len(jobs)} jobs to run, {done} runs '
        f'already done, workdir {workdir}', flush=True)
  start = time.time()
  if jobs:
    progress = _Progress(sum(len(j.seeds) for j in jobs) * config.episodes)
    try:
      if launcher == 'local':
        _run_local(experiment, workdir, jobs, plain, progress)
      else:
        _run_ray(experiment, workdir, jobs, plain, progress, ray_address)
    finally:
      progress.close()
  logging.info('Sweep done in %.0f s.', time.time() - start)
  if config.export_sources_to:
    report_lib.export_sources(workdir, experiment, config.export_sources_to)
  return report_lib.write_report([workdir], workdir)

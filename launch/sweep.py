"""Resumable sweeps of seeds and methods, on this machine or on Ray.

Workdir layout:
    config.json               the experiment's config, with the SHA-256 of
                              every source model (one that would change a
                              run's numbers is refused; more targets,
                              methods or seeds extend the sweep)
    .lock                     held (flock) by the sweep running on it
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
import fcntl
import glob
import json
import math
import multiprocessing
import os
import shlex
import socket
import sys
import threading
import time

from absl import logging
import tqdm

import baselines as baselines_lib
from configs import protocols
import hetero_suite
from hetero_suite import atomic
from launch import experiment as experiment_lib
from launch import jobs as jobs_lib
from launch import methods as methods_lib
from launch import report as report_lib


def _plain(config):
  return json.loads(config.to_json_best_effort()) if hasattr(
      config, 'to_json_best_effort') else dict(config)


# Keys added since workdirs were first written, with the value a workdir
# without them was made under: such a workdir resumes as before.
_LEGACY = {'agent': {}, 'protocol': 'gae',
           'ppo': {'bootstrap_truncation': True},
           'apgt': {'source_constants': 'clip'},
           'ptf': {'source_constants': 'clip'}}


def _result_config(plain):
  """The keys that change a run's numbers (source hashes apart)."""
  out = {k: v for k, v in plain.items()
         if k not in experiment_lib.EXECUTION_KEYS + ('source_sha256',)}
  for key, value in _LEGACY.items():
    if isinstance(value, dict):
      out[key] = dict(value, **(out.get(key) or {}))
    else:
      out.setdefault(key, value)
  return out


def merge_source_sha256(workdir, stored, new):
  """The union of the hashes; a source whose hash changed is refused.

  Adding or dropping a transfer method (and so the sources it hashes) is
  fine; a model that is not the one the workdir's runs were trained with is
  not.

  Raises:
    ValueError: naming the changed sources.
  """
  stored = stored or {}
  changed = sorted(s for s in set(stored) & set(new) if stored[s] != new[s])
  if changed:
    raise ValueError(
        f'The source models changed since workdir {workdir!r} was made '
        f'({", ".join(changed)}: SHA-256 differs); use another --workdir or '
        'restore the models it was trained with.')
  return dict(stored, **new)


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
    plain = dict(plain, source_sha256=merge_source_sha256(
        workdir, stored.get('source_sha256'), plain.get('source_sha256', {})))
  with atomic.atomic_open(path, 'w') as f:
    json.dump(plain, f, indent=1, sort_keys=True)


class WorkdirLock:
  """An exclusive lock on a workdir, held while a sweep runs on it.

  `flock` on `<workdir>/.lock`: the kernel releases it when the holder dies,
  whatever the signal, so a killed run leaves no stale lock. The file holds
  the holder's pid, for the message of the next one.
  """

  def __init__(self, workdir):
    self.path = os.path.join(workdir, '.lock')
    self._file = None

  def __enter__(self):
    # Opened without truncating: the holder's pid stays readable.
    try:
      f = open(self.path, 'a+')  # pylint: disable=consider-using-with
    except OSError as err:
      raise ValueError(f'Workdir {os.path.dirname(self.path)!r} is not '
                       f'writable: {err.strerror or err}.') from None
    try:
      fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
      f.seek(0)
      pid = f.read().strip() or '?'
      f.close()
      raise ValueError(f'workdir {os.path.dirname(self.path)} is in use by '
                       f'pid {pid}; wait for it, or use another --workdir.'
                       ) from None
    f.seek(0)
    f.truncate()
    f.write(str(os.getpid()))
    f.flush()
    self._file = f
    return self

  def __exit__(self, *exc):
    self._file.close()  # Releases the lock; the file may stay.
    self._file = None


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


class JobFailed(RuntimeError):
  """A job raised while training: a bug to see with its traceback, not a
  bad input (those are refused before anything runs). The jobs that ended
  before it are recorded; rerunning resumes."""


def _result(job, get):
  try:
    return get()
  except Exception as err:  # pylint: disable=broad-except
    raise JobFailed(f'job {job.key} failed: {type(err).__name__}: {err}; the '
                    'finished jobs are kept, rerun to resume') from err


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


_WORKER_QUEUE = None


def _watch_parent(parent_pid):
  """Ends this worker soon after the driver dies, whatever killed it.

  A SIGKILLed (or out-of-memory killed) driver runs no clean-up, and
  ProcessPoolExecutor's workers would train on, orphaned, for the rest of
  their job; when the driver dies, the worker's parent changes.
  """
  while True:
    if os.getppid() != parent_pid:
      os._exit(1)  # pylint: disable=protected-access
    time.sleep(0.5)


def _init_worker(queue, parent_pid):
  global _WORKER_QUEUE
  _WORKER_QUEUE = queue
  threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                   name='watch-parent').start()


def _worker_run_job(job, plain, metrics_path):
  # One torch thread per worker: the workers share the cores.
  return jobs_lib.run_job(job, plain, metrics_path, _WORKER_QUEUE, 1)


# Relative cost per env step of the paper's agents (measured from the
# reference sweeps' job times: PTF's option learning and source policies
# make it about 1.7x PPO; APGT's source critics about 1.1x).
_AGENT_COST = {'ptf': 1.7, 'apgt': 1.1}


def estimated_cost(job):
  """A rough relative cost of `job`, to start the longest jobs first.

  Runs x links (the physics and the episodes' lengths grow with the arm),
  more for the insert's wall contacts and for the costlier agents. Only the
  order of the jobs depends on it, never a result.
  """
  domain, n_links = hetero_suite.parse_domain(job.target.split('/')[0])
  agent = methods_lib.parse(job.method).agent
  return (len(job.seeds) * (1 + 0.25 * n_links)
          * (1.5 if domain == 'insert' else 1.0) * _AGENT_COST.get(agent, 1.0))


def _run_local(experiment, workdir, jobs, plain, progress):
  workers = min(experiment.config.num_workers, len(jobs))
  if workers == 1:  # In this process: no start-up cost, easy to debug.
    for job in jobs:
      record, checkpoint = _result(job, lambda job=job: jobs_lib.run_job(
          job, plain, os.path.join(workdir, 'metrics', job.key + '.jsonl'),
          _DirectQueue(progress)))
      _write_result(workdir, job, record, checkpoint)
      logging.info('Finished %s in %.0f s.', job.key, record['wall_seconds'])
    return
  context = multiprocessing.get_context('spawn')
  # A plain queue handed to the workers when they start (no manager process,
  # which would outlive a killed driver).
  queue = context.Queue()
  with concurrent.futures.ProcessPoolExecutor(
      workers, mp_context=context, initializer=_init_worker,
      initargs=(queue, os.getpid())) as pool:
    futures = {
        pool.submit(_worker_run_job, job, plain,
                    os.path.join(workdir, 'metrics', job.key + '.jsonl')): job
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
          record, checkpoint = _result(job, future.result)
          _write_result(workdir, job, record, checkpoint)
          logging.info('Finished %s in %.0f s.', job.key,
                       record['wall_seconds'])
    except BaseException:
      for future in pending:
        future.cancel()
      raise


def _import_ray():
  try:
    import ray  # pylint: disable=import-outside-toplevel
  except ImportError:
    raise ValueError("--launcher=ray needs Ray: pip install -e '.[ray]'"
                     ) from None
  return ray


RAY_TOKEN_FILE = os.path.expanduser('~/.ray/auth_token')


def _probe(ray_address, timeout=5.0):
  """Fails fast where nothing listens at a `host:port` address.

  `ray.init` waits on an address where no cluster runs (a stopped one) for
  minutes; a TCP connect says so at once.

  Raises:
    ValueError: one line, naming the address and what to check.
  """
  host, sep, port = ray_address.rpartition(':')
  if not sep or '://' in ray_address or not port.isdigit():
    return  # 'auto', ray:// client addresses: left to Ray.
  try:
    socket.create_connection((host, int(port)), timeout=timeout).close()
  except OSError as err:
    raise ValueError(
        f'cannot connect to the Ray cluster at {ray_address} '
        f'({err.strerror or err}): is it running? Start one with `ray start '
        f'--head --port={port}`, or leave out --ray_address for a Ray of '
        'the run\'s own.') from None


def connect_ray(num_workers, ray_address=None):
  """Starts a Ray of this run's own, or connects to a cluster.

  Returns:
    A function that undoes what this call did (shuts Ray down if it
    started or connected it), to call when the sweep ends.

  Raises:
    ValueError: Ray missing, or the cluster not reachable (one line: what
      to check).
  """
  ray = _import_ray()
  if ray.is_initialized():
    return lambda: None
  if not ray_address:
    # address='local' always starts a new local Ray: a bare ray.init() would
    # attach to whatever cluster `ray start` last recorded on this machine,
    # even one stopped since.
    ray.init(address='local', num_cpus=num_workers, include_dashboard=False,
             log_to_driver=False)
    return ray.shutdown
  _probe(ray_address)
  try:
    ray.init(address=ray_address, log_to_driver=False)
  except Exception as err:  # pylint: disable=broad-except
    # Ray raises ConnectionError, RuntimeError or its own errors here.
    first = next((line for line in str(err).splitlines() if line.strip()),
                 type(err).__name__)
    raise ValueError(
        f'cannot connect to the Ray cluster at {ray_address} ({first}). '
        f'Check that `ray status --address={ray_address}` works; a cluster '
        'with token authentication (Ray >= 2.59 enables it by default) '
        'needs RAY_AUTH_MODE=token in the launcher\'s environment and its '
        f'token in {RAY_TOKEN_FILE} or RAY_AUTH_TOKEN.') from None
  return ray.shutdown


def _run_ray(workdir, jobs, plain, progress):
  ray = _import_ray()
  remote = ray.remote(num_cpus=1)(jobs_lib.run_job)
  refs = {remote.remote(job, plain, None, None, 1): job for job in jobs}
  pending = list(refs)
  while pending:
    finished, pending = ray.wait(pending, num_returns=1)
    job = refs[finished[0]]
    record, checkpoint = _result(job, lambda ref=finished[0]: ray.get(ref))
    _write_result(workdir, job, record, checkpoint)
    progress.add(len(job.seeds) * record['episodes'],
                 int(sum(map(sum, record['success']))))
    logging.info('Finished %s on Ray in %.0f s.', job.key,
                 record['wall_seconds'])


def _inside(path, directory):
  path, directory = os.path.realpath(path), os.path.realpath(directory)
  return os.path.commonpath([path, directory]) == directory


def export_dir(config, workdir):
  """Where a sweep exports its source models (None: no export)."""
  if not config.export_sources:
    return None
  return config.export_sources_to or os.path.join(workdir, 'sources')


def check_export(experiment, workdir, overwrite):
  """Refuses, before training, an export that would replace a model outside
  the workdir (e.g. the shipped `baselines/sources/`) unless `overwrite`.

  Raises:
    ValueError: naming the files and the flag that allows it.
  """
  out = export_dir(experiment.config, workdir)
  if out is None:
    return
  if 'ppo' not in [m.name for m in experiment.methods]:
    raise ValueError('export_sources exports PPO runs, but methods has no '
                     'ppo; add it or set --config.export_sources=False.')
  if overwrite or _inside(out, workdir):
    return
  existing = [baselines_lib.source_path(t, out) for t in experiment.targets
              if os.path.exists(baselines_lib.source_path(t, out))]
  if existing:
    raise ValueError(
        f'Exporting sources would overwrite {", ".join(existing)}; pass '
        '--overwrite to replace them, or export elsewhere '
        '(--config.export_sources_to).')


def default_workdir(config):
  """`workdir/<name>`, or `workdir/<name>_<protocol>` off the default one."""
  suffix = '' if config.protocol == protocols.DEFAULT else (
      f'_{config.protocol}')
  return os.path.join('workdir', config.name + suffix)


def default_command(args=None):
  """The launcher's command line with `args` (default: this process's)."""
  args = sys.argv[1:] if args is None else args
  return shlex.join(['python', '-m', 'launch.run'] + list(args))


def run(config, workdir=None, launcher='local', ray_address=None,
        overwrite=False, command=None):
  """Runs (or resumes) the sweep of `config` and writes the report.

  Everything is checked before anything is written: the config (every
  agent is built once, `experiment.check_agents`), the export target, Ray,
  and the workdir's lock and config.

  Args:
    config: the experiment's ConfigDict.
    workdir: default `workdir/<config.name>`.
    launcher: 'local' or 'ray'.
    ray_address: a Ray cluster's address; default: a Ray of the run's own.
    overwrite: allow exporting source models over existing ones outside
      the workdir.
    command: the command line recorded with the runs and exported sources.

  Returns:
    The path of `report.md`.

  Raises:
    ValueError: for a bad config, workdir or launcher, a workdir in use,
      or one that holds runs of another config or other source models.
  """
  experiment = experiment_lib.build(config)
  if launcher not in ('local', 'ray'):
    raise ValueError(f"Unknown launcher {launcher!r}; valid: local, ray.")
  workdir = workdir or default_workdir(config)
  plain = _plain(config)
  experiment_lib.check_agents(experiment, plain)
  check_export(experiment, workdir, overwrite)
  if launcher == 'ray':
    _import_ray()
  plain['source_sha256'] = experiment.source_sha256()
  plain['command'] = command or default_command()
  # Ray is connected to before the workdir is touched: a cluster that
  # cannot be reached leaves nothing behind.
  disconnect = (connect_ray(config.num_workers, ray_address)
                if launcher == 'ray' else (lambda: None))
  try:
    try:
      os.makedirs(workdir, exist_ok=True)
    except OSError as err:
      raise ValueError(f'Workdir {workdir!r} is not writable: '
                       f'{err.strerror or err}.') from None
    with WorkdirLock(workdir):
      prepare_workdir(workdir, plain)
      _train(experiment, workdir, plain, launcher)
      out = export_dir(config, workdir)
      if out is not None:
        report_lib.export_sources(workdir, experiment, out, plain['command'])
      return report_lib.write_report([workdir], workdir)
  finally:
    disconnect()


def _train(experiment, workdir, plain, launcher):
  """Trains every run the workdir does not hold yet."""
  config = experiment.config
  # Longest first (LPT scheduling), on either launcher: a long job started
  # last would leave the other workers idle at the end of the sweep.
  jobs = sorted(pending_jobs(experiment, workdir), key=estimated_cost,
                reverse=True)
  done = len(experiment.seeds) * len(experiment.targets) * len(
      experiment.methods) - sum(len(j.seeds) for j in jobs)
  print(f'{config.name}: {len(jobs)} jobs to run, {done} runs already done, '
        f'workdir {workdir}', flush=True)
  start = time.time()
  if jobs:
    progress = _Progress(sum(len(j.seeds) for j in jobs) * config.episodes)
    try:
      if launcher == 'local':
        _run_local(experiment, workdir, jobs, plain, progress)
      else:
        _run_ray(workdir, jobs, plain, progress)
    finally:
      progress.close()
  seconds = time.time() - start
  logging.info('Sweep done in %.0f s.', seconds)
  if jobs:
    # One line per launch that trained anything: the wall time of a sweep
    # (its jobs' own times are in their records), for the report.
    line = {'started': time.strftime('%Y-%m-%dT%H:%M:%S',
                                     time.localtime(start)),
            'seconds': round(seconds, 1), 'jobs': len(jobs),
            'runs': sum(len(j.seeds) for j in jobs),
            'launcher': launcher, 'command': plain.get('command'),
            'commit': jobs_lib.code_version()}
    with open(os.path.join(workdir, 'sweeps.jsonl'), 'a') as f:
      f.write(json.dumps(line) + '\n')

"""Mid-job checkpoints: a stopped job resumes from its last update boundary.

A job trains for minutes (a 20-run cell of one method on one target). While
it trains, `launch.sweep.jobs.run_job` writes its whole state to the sweep's
checkpoint store about once every `config.checkpoint_seconds` (default 60;
0 writes none), at an update boundary:

    <checkpoint_dir>/<job>.pt     the agent's `train_state()`, the
                                  environments' `get_state()`, the loop's
                                  state, the records so far
    <checkpoint_dir>/<job>.json   what it holds, for the stop message
    <checkpoint_dir>/WORKDIR      the workdir whose checkpoints these are

`config.checkpoint_dir` is `<workdir>/resume` by default; a directory every
Ray node mounts, or a URI (`launch.sweep.storage`), lets Ray tasks write
theirs too, so that a task Ray retries (a lost worker or node) resumes.
Each file is written whole (`launch.sweep.storage`), the `.pt` first. The
`.pt` holds its own summary, and the `.json` is written from it with the
`.pt`'s SHA-256: a stop between the two leaves the older `.json`, which
then names another file, and the summary is read from the `.pt` itself
(`summary`), so the stop message never claims more or less than the
checkpoint holds. A rerun (or a retried Ray task) continues each unfinished
job from its checkpoint, and the finished result equals an uninterrupted
run's bit for bit on the same CPU (tests/test_resume.py, tests/test_ray.py).
A job's checkpoint is deleted once its result is written, so a finished
sweep leaves none; that of a job a rerun does not run (another method,
another batch of seeds) is kept for the sweep that does.

The file holds tensors and plain data only and is read with
`torch.load(weights_only=True)`. A checkpoint written under another config
is refused in one line; one written by another code version is set aside
(the job restarts), since its resumed run would be neither version's.
An agent without the optional pair `train_state` / `load_train_state`
(`agents.core.resumable`) writes none: its jobs restart, as the stop
message says.
"""

import hashlib
import io
import json
import os
import time

import torch

from agents import core as agents_core
from agents import train_state
from hetero_suite import atomic
from launch.scoring import settings
from launch.sweep import storage

FORMAT = 'hetero-suite-resume/1'
DIR = 'resume'
# The file naming the workdir a store's checkpoints belong to.
OWNER = 'WORKDIR'


def store_of(workdir, config):
  """The checkpoint store of the sweep in `workdir` under `config`:
  `config.checkpoint_dir`, or `<workdir>/resume` where it is unset.

  Raises:
    ValueError: one line, for a location that cannot be opened
      (`launch.sweep.storage.open_store`).
  """
  location = config.get('checkpoint_dir') or os.path.join(
      os.path.abspath(workdir), DIR)
  return storage.open_store(location)


def claim(store, workdir, config):
  """Marks a `config.checkpoint_dir` as `workdir`'s, where it is nobody's
  yet (the default, inside the workdir, moves with it and needs no mark).

  Two sweeps sharing one store would each take the other's checkpoints
  for their own, or delete them as finished.

  Raises:
    ValueError: one line, where the store holds another workdir's.
  """
  if not config.get('checkpoint_dir'):
    return
  workdir = os.path.abspath(workdir)
  owner = store.read(OWNER)
  if owner is None:
    store.write(OWNER, workdir.encode())
  elif owner.decode() != workdir:
    raise ValueError(f'checkpoint_dir {store.location} holds the checkpoints '
                     f'of the workdir {owner.decode()}, not {workdir}; give '
                     'each sweep a checkpoint_dir of its own.')


def names(job):
  """(`.pt`, `.json`): the names of `job`'s checkpoint files in a store."""
  return job.key + '.pt', job.key + '.json'


def workdir_of(metrics_path):
  """The workdir a job knows by its metrics file
  (`<workdir>/metrics/<job>.jsonl`), or None without one (a Ray task)."""
  if not metrics_path:
    return None
  return os.path.dirname(os.path.dirname(os.path.abspath(metrics_path)))


def config_digest(config, job):
  """What a checkpoint must have been written under: the keys that change
  a run's numbers (`launch.scoring.settings`) and the job itself."""
  identity = {'config': settings.result_config(config), 'job': job.key,
              'method': job.method, 'target': job.target,
              'seeds': list(job.seeds)}
  return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()
                        ).hexdigest()


def write(store, job, state, summary):
  """Writes `job`'s checkpoint, each file whole: `state` (a tree of tensors
  and plain data) with `summary` (plain JSON) in it to the `.pt`, then, once
  the `.pt` is in place, `summary` and the `.pt`'s SHA-256 beside it."""
  pt, js = names(job)
  buffer = io.BytesIO()
  torch.save(dict(state, summary=summary), buffer)
  data = buffer.getvalue()
  store.write(pt, data)
  store.write(js, json.dumps(dict(
      summary, pt_sha256=hashlib.sha256(data).hexdigest())).encode())


def _load(data):
  return torch.load(io.BytesIO(data), weights_only=True)


def summary(store, key):
  """The summary of job `key`'s checkpoint: the `.json`'s, where it names
  the `.pt` in place (by SHA-256), else the `.pt`'s own (a stop between
  the two writes); None without a readable `.pt`."""
  data = store.read(key + '.pt')
  if data is None:
    return None
  try:
    found = json.loads(store.read(key + '.json') or b'null')
  except ValueError:
    found = None
  if isinstance(found, dict) and found.get('pt_sha256') == hashlib.sha256(
      data).hexdigest():
    return found
  try:
    return _load(data).get('summary')
  except Exception:  # pylint: disable=broad-except
    return None  # Unreadable: the job's own read says so.


def read(store, job, config, code_version):
  """`job`'s checkpoint, or None where it has none (or one of another code
  version, set aside with a line on stdout).

  Raises:
    ValueError: one line, for a checkpoint written under another config or
      a file that is not one.
  """
  name = names(job)[0]
  where = store.describe(name)
  data = store.read(name)
  if data is None:
    return None
  try:
    state = _load(data)
  except Exception as err:  # pylint: disable=broad-except
    # One line: torch's own message runs to several.
    first = (str(err).strip().splitlines() or [type(err).__name__])[0]
    raise ValueError(f'{where} is not a readable checkpoint ({first}); '
                     'delete it to restart the job.') from None
  if not isinstance(state, dict) or state.get('format') != FORMAT:
    raise ValueError(f'{where} is not a {FORMAT} checkpoint; delete it to '
                     'restart the job.')
  if state.get('config_digest') != config_digest(config, job):
    raise ValueError(f'{where} was written under another config than this '
                     "sweep's (or for another job); delete it to restart "
                     'the job.')
  if state.get('code_version') != code_version:
    print(f'{job.key}: its checkpoint is from code {state.get("code_version")}'
          f', not {code_version}; the job restarts.', flush=True)
    remove(store, job)
    return None
  return state


def remove(store, job):
  """Deletes `job`'s checkpoint files, if any."""
  for name in names(job):
    store.remove(name)


def remove_finished(store, workdir):
  """Deletes the checkpoints of jobs whose result is written in `workdir`
  (a stop between the result and the checkpoint's removal leaves one), and
  the partial files of cut writes. Those of jobs this sweep does not run
  (other methods, or other batches of seeds) are kept for the sweep that
  does."""
  for name in store.names():
    if name.startswith(storage.PARTIAL_PREFIX):
      # A write that a stop cut short leaves its partial file (the
      # checkpoint it would have replaced is whole); the sweep holds the
      # workdir's lock, and the store is its own (`claim`), so no writer
      # of it is running now.
      store.remove(name)
    elif name != OWNER and os.path.exists(os.path.join(
        workdir, 'runs', name.rsplit('.', 1)[0] + '.json')):
      store.remove(name)


def check(store, pending, config):
  """Refuses, before any job starts, a checkpoint of a pending job that was
  written under another config (read from its summary).

  Raises:
    ValueError: one line naming the file.
  """
  for job in pending:
    found = summary(store, job.key)
    if found is None:
      continue  # None, or none readable: the job's own read decides.
    if found.get('config_digest') != config_digest(config, job):
      raise ValueError(f'{store.describe(names(job)[0])} was written under '
                       "another config than this sweep's (or for another "
                       'job); delete it to restart the job.')


def kept(store):
  """(jobs, episodes, budget episodes) the store's checkpoints hold."""
  jobs = episodes = budget = 0
  for name in store.names():
    if name.startswith(storage.PARTIAL_PREFIX) or not name.endswith('.pt'):
      continue
    found = summary(store, name[:-len('.pt')])
    if found is None:
      continue
    jobs += 1
    episodes += found['episodes_done']
    budget += found['episodes_budget']
  return jobs, episodes, budget


def open_metrics(path, keep_lines):
  """`path` opened for appending a job's per-update lines: afresh where
  `keep_lines` is None, else keeping its first `keep_lines` lines (those
  of the updates a resumed job's checkpoint holds)."""
  if keep_lines is None or not os.path.exists(path):
    return open(path, 'w')  # pylint: disable=consider-using-with
  with open(path) as f:
    lines = f.readlines()[:keep_lines]
  with atomic.atomic_open(path, 'w') as f:
    f.writelines(lines)
  return open(path, 'a')  # pylint: disable=consider-using-with


class Checkpoints:
  """One job's checkpoints: restored at its start, written while it trains.

  Built by `of`, which gives None where the job writes none (no store,
  `checkpoint_seconds` 0, or an agent without the pair).
  """

  def __init__(self, store, job, config, agent, venv, code_version):
    self._store, self._job, self._config = store, job, config
    self._agent, self._venv, self._code = agent, venv, code_version
    self._every = float(config.get('checkpoint_seconds', 60))
    self._last = time.monotonic()

  @classmethod
  def of(cls, job, config, store, agent, venv, code_version):
    if (store is None or not config.get('checkpoint_seconds', 60)
        or not agents_core.resumable(agent)):
      return None
    return cls(store, job, config, agent, venv, code_version)

  def restore(self):
    """Loads the job's checkpoint into the agent and the envs; returns the
    rest of it (`loop`, and what `write` was given), or None."""
    saved = read(self._store, self._job, self._config, self._code)
    if saved is None:
      return None
    self._agent.load_train_state(saved['agent'])
    self._venv.set_state(train_state.decode(saved['env']))
    return train_state.decode(saved['extra']) | {'loop': saved['loop']}

  def due(self):
    return time.monotonic() - self._last >= self._every

  def write(self, loop_state, extra):
    """Writes the checkpoint: the agent's and the envs' state now, the
    loop's (`loop_state()`), and `extra` (the job's records so far)."""
    job = self._job
    write(self._store, job, {
        'format': FORMAT, 'job': job.key,
        'config_digest': config_digest(self._config, job),
        'code_version': self._code,
        'agent': self._agent.train_state(),
        'env': train_state.encode(self._venv.get_state(), 'env state'),
        'loop': loop_state(),
        'extra': train_state.encode(extra, 'job records')},
          {'config_digest': config_digest(self._config, job),
           'code_version': self._code,
           'episodes_done': extra['tally']['episodes'],
           'episodes_budget': len(job.seeds) * self._config['episodes'],
           'method': job.method, 'written': time.time()})
    self._last = time.monotonic()

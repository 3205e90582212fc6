"""Mid-job checkpoints: a stopped job resumes from its last update boundary.

A job trains for minutes (a 20-run cell of one method on one target). While
it trains, `launch.sweep.jobs.run_job` writes its whole state here about
once every `config.checkpoint_seconds` (default 60; 0 writes none), at an
update boundary:

    <workdir>/resume/<job>.pt     the agent's `train_state()`, the
                                  environments' `get_state()`, the loop's
                                  state, the records so far
    <workdir>/resume/<job>.json   what it holds, for the stop message

Both are written atomically, the `.pt` first, so a SIGKILL at any moment
leaves the last whole checkpoint. The `.pt` holds its own summary, and the
`.json` is written from it with the `.pt`'s SHA-256: a SIGKILL between the
two leaves the older `.json`, which then names another file, and the
summary is read from the `.pt` itself (`summary`), so the stop message
never claims more or less than the checkpoint holds. A rerun continues each unfinished job
from its checkpoint, and the finished result equals an uninterrupted run's
bit for bit on the same CPU (tests/test_resume.py). A job's checkpoint is
deleted once its result is written, so a finished workdir holds none; that
of a job a rerun does not run (another method, another batch of seeds) is
kept for the sweep that does.

The file holds tensors and plain data only and is read with
`torch.load(weights_only=True)`. A checkpoint written under another config
is refused in one line; one written by another code version is set aside
(the job restarts), since its resumed run would be neither version's.
An agent without the optional pair `train_state` / `load_train_state`
(`agents.core.resumable`) writes none: its jobs restart, as the stop
message says.
"""

import glob
import hashlib
import json
import os
import time

import torch

from agents import core as agents_core
from agents import train_state
from hetero_suite import atomic
from launch.scoring import settings

FORMAT = 'hetero-suite-resume/1'
DIR = 'resume'


def paths(workdir, job):
  """(`.pt`, `.json`) of `job`'s checkpoint in `workdir`."""
  stem = os.path.join(workdir, DIR, job.key)
  return stem + '.pt', stem + '.json'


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


def write(workdir, job, state, summary):
  """Writes `job`'s checkpoint atomically: `state` (a tree of tensors and
  plain data) with `summary` (plain JSON) in it to the `.pt`, then, from
  the `.pt` in place, `summary` and the `.pt`'s SHA-256 beside it."""
  pt, js = paths(workdir, job)
  os.makedirs(os.path.dirname(pt), exist_ok=True)
  with atomic.atomic_open(pt, 'wb') as f:
    torch.save(dict(state, summary=summary), f)
  _write_summary(js, dict(summary, pt_sha256=_sha256(pt)))


def _write_summary(path, summary):
  with atomic.atomic_open(path, 'w') as f:
    json.dump(summary, f)


def _sha256(path):
  digest = hashlib.sha256()
  with open(path, 'rb') as f:
    for block in iter(lambda: f.read(1 << 20), b''):
      digest.update(block)
  return digest.hexdigest()


def summary(js):
  """The summary of the checkpoint whose `.json` is `js`: the `.json`'s,
  where it names the `.pt` in place (by SHA-256), else the `.pt`'s own
  (a stop between the two writes); None without a readable `.pt`."""
  pt = js[:-len('.json')] + '.pt'
  try:
    with open(js) as f:
      found = json.load(f)
  except (OSError, ValueError):
    found = None
  if not os.path.exists(pt):
    return None
  if found is not None and found.get('pt_sha256') == _sha256(pt):
    return found
  try:
    return torch.load(pt, weights_only=True).get('summary')
  except Exception:  # pylint: disable=broad-except
    return None  # Unreadable: the job's own read says so.


def read(workdir, job, config, code_version):
  """`job`'s checkpoint, or None where it has none (or one of another code
  version, set aside with a line on stdout).

  Raises:
    ValueError: one line, for a checkpoint written under another config or
      a file that is not one.
  """
  pt, _ = paths(workdir, job)
  if not os.path.exists(pt):
    return None
  try:
    state = torch.load(pt, weights_only=True)
  except Exception as err:  # pylint: disable=broad-except
    # One line: torch's own message runs to several.
    first = (str(err).strip().splitlines() or [type(err).__name__])[0]
    raise ValueError(f'{pt} is not a readable checkpoint ({first}); delete '
                     'it to restart the job.') from None
  if not isinstance(state, dict) or state.get('format') != FORMAT:
    raise ValueError(f'{pt} is not a {FORMAT} checkpoint; delete it to '
                     'restart the job.')
  if state.get('config_digest') != config_digest(config, job):
    raise ValueError(f'{pt} was written under another config than this '
                     "sweep's (or for another job); delete it to restart "
                     'the job.')
  if state.get('code_version') != code_version:
    print(f'{job.key}: its checkpoint is from code {state.get("code_version")}'
          f', not {code_version}; the job restarts.', flush=True)
    remove(workdir, job)
    return None
  return state


def remove(workdir, job):
  """Deletes `job`'s checkpoint files, if any."""
  for path in paths(workdir, job):
    try:
      os.remove(path)
    except FileNotFoundError:
      pass


def remove_finished(workdir):
  """Deletes the checkpoints of jobs whose result is written (a stop
  between the result and the checkpoint's removal leaves one), and the
  half-written files of cut writes. Those of jobs this sweep does not run
  (other methods, or other batches of seeds) are kept for the sweep that
  does."""
  for path in glob.glob(os.path.join(workdir, DIR, '*')):
    stem = os.path.basename(path).rsplit('.', 1)[0]
    if os.path.exists(os.path.join(workdir, 'runs', stem + '.json')):
      os.remove(path)
  # A write that a SIGKILL cut short leaves its temporary file (the
  # checkpoint it would have replaced is whole); the sweep holds the
  # workdir's lock, so no writer of this workdir is running now.
  for path in glob.glob(os.path.join(workdir, DIR, '.tmp-*')):
    os.remove(path)


def check(workdir, pending, config):
  """Refuses, before any job starts, a checkpoint of a pending job that was
  written under another config (read from its `.json`).

  Raises:
    ValueError: one line naming the file.
  """
  for job in pending:
    _, js = paths(workdir, job)
    found = summary(js)
    if found is None:
      continue  # None, or none readable: the job's own read decides.
    if found.get('config_digest') != config_digest(config, job):
      raise ValueError(f'{js[:-5]}.pt was written under another config than '
                       "this sweep's (or for another job); delete it to "
                       'restart the job.')


def kept(workdir):
  """(jobs, episodes, budget episodes) the workdir's checkpoints hold."""
  jobs = episodes = budget = 0
  for path in glob.glob(os.path.join(workdir, DIR, '*.pt')):
    found = summary(path[:-len('.pt')] + '.json')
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

  Built by `of`, which gives None where the job writes none (no workdir,
  `checkpoint_seconds` 0, or an agent without the pair).
  """

  def __init__(self, workdir, job, config, agent, venv, code_version):
    self._workdir, self._job, self._config = workdir, job, config
    self._agent, self._venv, self._code = agent, venv, code_version
    self._every = float(config.get('checkpoint_seconds', 60))
    self._last = time.monotonic()

  @classmethod
  def of(cls, job, config, metrics_path, agent, venv, code_version):
    workdir = workdir_of(metrics_path)
    if (workdir is None or not config.get('checkpoint_seconds', 60)
        or not agents_core.resumable(agent)):
      return None
    return cls(workdir, job, config, agent, venv, code_version)

  def restore(self):
    """Loads the job's checkpoint into the agent and the envs; returns the
    rest of it (`loop`, and what `write` was given), or None."""
    saved = read(self._workdir, self._job, self._config, self._code)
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
    write(self._workdir, job, {
        'format': FORMAT, 'job': job.key,
        'config_digest': config_digest(self._config, job),
        'code_version': self._code,
        'agent': self._agent.train_state(),
        'env': train_state.encode(self._venv.get_state(), 'env state'),
        'loop': loop_state(),
        'extra': train_state.encode(extra, 'job records')},
          {'config_digest': config_digest(self._config, job),
           'episodes_done': extra['tally']['episodes'],
           'episodes_budget': len(job.seeds) * self._config['episodes'],
           'method': job.method, 'written': time.time()})
    self._last = time.monotonic()

"""A sweep's workdir: its identity, its lock, the runs it holds, its files.

Layout:
    config.json               the experiment's config, with the SHA-256 of
                              every source model (one that would change a
                              run's numbers is refused; more targets,
                              methods or seeds extend the sweep)
    .lock                     held (flock) by the sweep running on it
    runs/<job>.json           one completed job: every run's learning
                              episodes (written atomically on completion)
    checkpoints/<job>.pt      the job's final models
    metrics/<job>.jsonl       per-update metrics, appended while training
    sweeps.jsonl              one line per launch that trained anything,
                              with its wall time and its end (`done`,
                              `interrupted`, `failed`, `killed`)
    launch.json               the launch training now (gone when it ends;
                              one the next start finds was killed)
    report.md, report.json, curves.png, curves_reward.png, selection.png
                                                      (launch.report)

A run (target, method, seed) is done when some `runs/*.json` holds it;
rerunning the same command skips done runs and trains the rest, with the
same numbers as an uninterrupted sweep on the same machine (a job is the
unit of work: its runs are trained batched and written together, so a
resume reruns whole jobs, batched as the sweep would have; batched runs
agree with runs trained alone only up to float32 rounding).
"""

import fcntl
import glob
import json
import os
import time

from configs import protocols
from hetero_suite import atomic
from launch.scoring import settings

def plain(config):
  """A ConfigDict (or a dict) as the plain dict that workers are handed."""
  return json.loads(config.to_json_best_effort()) if hasattr(
      config, 'to_json_best_effort') else dict(config)


def default_workdir(config):
  """`workdir/<name>`, or `workdir/<name>_<protocol>` off the default one."""
  suffix = '' if config.protocol == protocols.DEFAULT else (
      f'_{config.protocol}')
  return os.path.join('workdir', config.name + suffix)


def _differing_keys(old, new, prefix=''):
  """The dotted keys on which two configs differ, to the leaf
  (`ppo.architecture`, not `ppo`), sorted."""
  out = []
  for key in sorted(set(old) | set(new)):
    a, b = old.get(key), new.get(key)
    if a == b:
      continue
    if isinstance(a, dict) and isinstance(b, dict):
      out += _differing_keys(a, b, f'{prefix}{key}.')
    else:
      out.append(f'{prefix}{key}')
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


def _not_writable(workdir, err):
  return ValueError(f'Workdir {workdir!r} is not writable: '
                    f'{err.strerror or err}.')


def create(workdir):
  """Makes `workdir` (and its parents); ValueError where it cannot."""
  try:
    os.makedirs(workdir, exist_ok=True)
  except OSError as err:
    raise _not_writable(workdir, err) from None


def prepare(workdir, config):
  """Creates `workdir`'s layout, or checks that it holds the same config.

  Args:
    workdir: the sweep's workdir.
    config: the plain config, with `source_sha256` and `command`.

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
    raise _not_writable(workdir, err) from None
  path = os.path.join(workdir, 'config.json')
  if os.path.exists(path):
    with open(path) as f:
      stored = json.load(f)
    old, new = settings.result_config(stored), settings.result_config(config)
    if old != new:
      keys = _differing_keys(old, new)
      raise ValueError(
          f'Workdir {workdir!r} holds a different config (differs in: '
          f'{", ".join(keys)}); use another --workdir or the same config.')
    config = dict(config, source_sha256=merge_source_sha256(
        workdir, stored.get('source_sha256'), config.get('source_sha256', {})))
  with atomic.atomic_open(path, 'w') as f:
    json.dump(config, f, indent=1, sort_keys=True)


class Lock:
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
      raise _not_writable(os.path.dirname(self.path), err) from None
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


def metrics_path(workdir, job):
  """Where `job`'s per-update metrics are appended while it trains."""
  return os.path.join(workdir, 'metrics', job.key + '.jsonl')


def write_result(workdir, job, record, checkpoint):
  """Writes a finished job's checkpoint, then its record, each atomically."""
  with atomic.atomic_open(
      os.path.join(workdir, 'checkpoints', job.key + '.pt'), 'wb') as f:
    f.write(checkpoint)
  # The record last: a run counts as done only once its files are whole.
  with atomic.atomic_open(os.path.join(workdir, 'runs', job.key + '.json'),
                          'w') as f:
    json.dump(record, f)


LAUNCH = 'launch.json'
# Seconds between the running launch's heartbeats (`launch.json`'s mtime):
# how precisely a killed launch's wall time is known.
HEARTBEAT_SECONDS = 10.0


def begin_launch(workdir, jobs, launcher, command, commit):
  """Records the launch that starts training `jobs` (`launch.json`); one
  a SIGKILL left behind is logged first (`log_killed`, by the driver)."""
  start = time.time()
  record = {'started': time.strftime('%Y-%m-%dT%H:%M:%S',
                                     time.localtime(start)),
            'start_time': start, 'jobs': len(jobs),
            'runs': sum(len(j.seeds) for j in jobs), 'launcher': launcher,
            'command': command, 'commit': commit}
  with atomic.atomic_open(os.path.join(workdir, LAUNCH), 'w') as f:
    json.dump(record, f)


def heartbeat(workdir):
  """Marks the running launch alive now (its record's mtime)."""
  try:
    os.utime(os.path.join(workdir, LAUNCH))
  except FileNotFoundError:
    pass


def _log(workdir, record, seconds, end):
  line = {k: v for k, v in record.items() if k != 'start_time'}
  line.update(seconds=round(max(seconds, 0.0), 1), end=end)
  with open(os.path.join(workdir, 'sweeps.jsonl'), 'a') as f:
    f.write(json.dumps(line) + '\n')
  os.remove(os.path.join(workdir, LAUNCH))


def _read_launch(workdir):
  try:
    with open(os.path.join(workdir, LAUNCH)) as f:
      return json.load(f)
  except (OSError, ValueError):
    return None


def end_launch(workdir, end):
  """Appends the running launch's line to `sweeps.jsonl`: its wall time
  and its `end` ('done', 'interrupted' or 'failed')."""
  record = _read_launch(workdir)
  if record is not None:
    _log(workdir, record, time.time() - record['start_time'], end)


def log_killed(workdir):
  """Logs a launch that a SIGKILL (an out-of-memory kill, a lost machine)
  ended: a `launch.json` found at a start, whose holder of the lock is
  gone. Its wall time runs to its last heartbeat."""
  path = os.path.join(workdir, LAUNCH)
  record = _read_launch(workdir)
  if record is None:
    if os.path.exists(path):
      os.remove(path)  # Unreadable: nothing to log.
    return
  _log(workdir, record, os.path.getmtime(path) - record['start_time'],
       'killed')

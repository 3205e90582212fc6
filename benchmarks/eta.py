"""How true the sweep's ETA is: record a sweep's progress, then replay it.

    python -m benchmarks.eta record FILE --config=configs/insert4.py [...]
    python -m benchmarks.eta replay FILE [--every=30] [--truth=SECONDS]

`record` runs `python -m launch.run` with the flags after FILE, as a user
would, and writes to FILE (JSON lines) the jobs it ran and every progress
event the driver got, with its time (summed per job over half a second):
the timeline the bar lived through. `replay` feeds a timeline to
`launch.sweep.progress.Progress` on a fake clock and prints the ETA it
shows every `--every` seconds against the truth, the seconds that were in
fact left until the last job ended, and the worst error from the first
minute on. A killed launch has no end of its own: `--truth` gives the
seconds its sweep would have taken (an uninterrupted one's). The replay
computes the priors afresh, so a recorded timeline tests today's ETA
(tests/test_eta.py replays three of the main job's).
"""

import gzip
import json
import os
import sys
import time

# Seconds over which one job's events are summed into one line.
_BIN = 0.5


def _open(path, mode='rt'):
  return (gzip.open if path.endswith('.gz') else open)(path, mode)


def record(path, argv):
  """Runs `launch.run` with `argv`, writing its timeline to `path`."""
  # Before launch.run is imported: it keeps the command line it was given
  # for the workdir's records.
  sys.argv = ['launch.run'] + list(argv)
  from absl import app  # pylint: disable=import-outside-toplevel
  from launch import run  # pylint: disable=import-outside-toplevel
  from launch.sweep import progress as progress_lib  # pylint: disable=import-outside-toplevel
  out = _open(path, 'wt')
  t0 = time.monotonic()
  pending = {}  # key: (episodes, successes, steps, first, last) unwritten.
  cls = progress_lib.Progress
  init, add, done = cls.__init__, cls.add, cls.job_done

  def now():
    return round(time.monotonic() - t0, 3)

  def write(line):
    out.write(json.dumps(line) + '\n')
    out.flush()

  def flush(key):
    # Stamped when written, so that the file's times never go back.
    if key in pending:
      e, s, steps, _, _ = pending.pop(key)
      write({'t': now(), 'key': key, 'episodes': e, 'successes': s,
             'steps': steps})

  def patched_init(self, jobs, episodes, *args, **kwargs):
    write({'t': now(), 'episodes': episodes,
           'done_runs': kwargs.get('done_runs', 0),
           'workers': kwargs.get('workers'),
           'protocol': run._CONFIG.value.protocol,  # pylint: disable=protected-access
           'time_limit': run._CONFIG.value.time_limit,  # pylint: disable=protected-access
           'jobs': [{'key': j.key, 'target': j.target, 'method': j.method,
                     'seeds': list(j.seeds)} for j in jobs]})
    init(self, jobs, episodes, *args, **kwargs)

  def patched_add(self, episodes, successes, key=None, steps=None):
    if episodes == 0:  # A start: kept apart, at its own time.
      flush(key)
      write({'t': now(), 'key': key, 'episodes': 0, 'successes': 0,
             'steps': 0})
    else:
      e, s, n, first, _ = pending.get(key, (0, 0, 0, now(), None))
      n = None if n is None or steps is None else n + steps
      pending[key] = (e + episodes, s + successes, n, first, now())
      if now() - first >= _BIN:
        flush(key)
    return add(self, episodes, successes, key, steps)

  def patched_done(self, job, message, seconds=None):
    flush(job.key)
    write({'t': now(), 'done': job.key, 'seconds': seconds})
    return done(self, job, message, seconds)

  cls.__init__, cls.add, cls.job_done = patched_init, patched_add, patched_done
  try:
    app.run(run.main, flags_parser=run._parse_flags)  # pylint: disable=protected-access
  finally:
    for key in list(pending):
      flush(key)
    write({'t': now(), 'exit': True})
    out.close()


def load(path):
  """(header, events) of a recorded timeline."""
  with _open(path) as f:
    lines = [json.loads(line) for line in f if line.strip()]
  if not lines or 'jobs' not in lines[0]:
    raise SystemExit(f'error: {path} holds no sweep\'s timeline (its launch '
                     'ended before any job ran)')
  return lines[0], lines[1:]


class _Clock:

  def __init__(self):
    self.now = 0.0

  def __call__(self):
    return self.now


def replay(header, events, every=10.0, truth=None):
  """[(t, eta seconds or None, grounded, seconds truly left)] every `every`
  seconds of the recorded sweep, until its last job ended.

  Args:
    header, events: a timeline, as `load` gives it.
    every: seconds between the readings.
    truth: the sweep's seconds from its start to its last job's end; None:
      the timeline's (a killed launch's has none).
  """
  import io  # pylint: disable=import-outside-toplevel
  from launch.sweep import costs  # pylint: disable=import-outside-toplevel
  from launch.sweep import experiment  # pylint: disable=import-outside-toplevel
  from launch.sweep import progress as progress_lib  # pylint: disable=import-outside-toplevel
  jobs = [experiment.Job(j['target'], j['method'], tuple(j['seeds']))
          for j in header['jobs']]
  by_key = {j.key: j for j in jobs}
  clock = _Clock()
  clock.now = header['t']
  progress = progress_lib.Progress(
      jobs, header['episodes'], done_runs=header.get('done_runs', 0),
      file=io.StringIO(), plain=True, clock=clock,
      priors=costs.priors(jobs, header['episodes'], header['protocol']),
      workers=header.get('workers'),
      steps=costs.steps(jobs, header['episodes'], header['protocol'],
                        header.get('time_limit', 2.0)))
  dones = [e['t'] for e in events if 'done' in e]
  if truth is None:
    if len(dones) < len(jobs):
      raise ValueError('the timeline ends before its jobs did (a killed '
                       'launch): give its sweep\'s length as truth')
    truth = max(dones)
  # A killed launch's readings end with its last event.
  end = min(truth, max([e['t'] for e in events] + [header['t']]))
  out, next_reading = [], header['t']
  stdout = sys.stdout
  sys.stdout = io.StringIO()  # job_done's `finished` lines.
  try:
    for event in events + [{'t': truth, 'end': True}]:
      while next_reading <= min(event['t'], end):
        clock.now = next_reading
        seconds, grounded = progress.eta_estimate()
        out.append((next_reading, seconds, grounded, truth - next_reading))
        next_reading += every
      clock.now = event['t']
      if 'done' in event:
        progress.job_done(by_key[event['done']], '', event.get('seconds'))
      elif 'key' in event:
        progress.add(event['episodes'], event['successes'], event['key'],
                     event.get('steps'))
  finally:
    sys.stdout = stdout
  return out


def worst_error(readings, after=60.0, floor=10.0):
  """The largest |ETA - truth| / truth of the readings from `after` s on,
  while more than `floor` s are left (in the last seconds a second is a
  large share), and its reading; (None, reading) where one of them had no
  ETA, (0.0, None) where none is that late."""
  worst, at = 0.0, None
  for reading in readings:
    t, seconds, _, left = reading
    if t < after or left <= floor:
      continue
    if seconds is None:
      return None, reading
    error = abs(seconds - left) / left
    if error >= worst:
      worst, at = error, reading
  return worst, at


def _minutes(seconds):
  if seconds is None:
    return '?'
  minutes, seconds = divmod(int(round(seconds)), 60)
  return f'{minutes:d}:{seconds:02d}'


def main(argv):
  if len(argv) < 3 or argv[1] not in ('record', 'replay'):
    raise SystemExit('usage: python -m benchmarks.eta record FILE '
                     '[launch.run flags] | replay FILE [--every=S] '
                     '[--truth=S]')
  if argv[1] == 'record':
    record(argv[2], argv[3:])
    return
  options = dict(a[2:].split('=', 1) for a in argv[3:])
  bad = set(options) - {'every', 'truth'}
  if bad:
    raise SystemExit(f'error: unknown flags {sorted(bad)}; valid: --every, '
                     '--truth')
  header, events = load(argv[2])
  truth = float(options['truth']) if 'truth' in options else None
  readings = replay(header, events, float(options.get('every', 30)), truth)
  print(f'{os.path.basename(argv[2])}: {len(header["jobs"])} jobs, '
        f'{header.get("workers")} workers')
  print('| elapsed | ETA shown | truly left | error |')
  print('|---:|---:|---:|---:|')
  for t, seconds, grounded, left in readings:
    error = ('-' if seconds is None or left <= 0 else
             f'{100 * (seconds - left) / left:+.0f}%')
    shown = ('' if grounded or seconds is None else '~') + _minutes(seconds)
    print(f'| {_minutes(t)} | {shown} | {_minutes(left)} | {error} |')
  worst, at = worst_error(readings)
  if at is None:
    print('no reading from the first minute on with 10 s left')
  elif worst is None:
    print('no ETA at', _minutes(at[0]))
  else:
    print(f'worst error from the first minute on, while more than 10 s were '
          f'left: {100 * worst:.0f}% (at {_minutes(at[0])})')


if __name__ == '__main__':
  main(sys.argv)

"""The progress of a sweep: learning episodes, live success, and an ETA.

The executors feed `Progress` the learning episodes of the running jobs as
they end, with their control steps (`add`, from
`launch.sweep.jobs.run_job`'s progress queue; a Ray task's through
`launch.sweep.ray_executor.Batched`, every few seconds), each finished job
(`job_done`), and a `tick` now and then while they wait. The ETA comes from
`launch.sweep.eta`: each job's prior cost from the references
(`launch.sweep.costs`), this machine's speed from the jobs measured here,
and the schedule of the jobs left over the workers; `eta ~` until a job
has been measured here.
Runs a resumed workdir already holds count in the bar, not in any rate. The
live success is each running job's own, over its last episode events
(`success 0.53 / 0.41`, in the order the jobs started), or, between jobs,
the last finished job's: a blend of jobs would jump whenever a fresh job
starts at 0.

Where stderr is a terminal the bar is redrawn in place; elsewhere (a file, a
batch scheduler's log) a redraw per event would fill the file with hundreds
of KB of them, so a plain line is written instead: once at the start, once
the ETA is first measured, at each finished job, every `PLAIN_INTERVAL`
seconds, and at the end. The `finished JOB in N s` lines go to stdout in
both cases.
"""

import sys
import time

import tqdm

from launch.sweep import eta as eta_lib

_FORMAT = ('{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} ep '
           '[{elapsed}{postfix}]')

# Seconds between the plain lines written where stderr is not a terminal.
PLAIN_INTERVAL = 60.0
# Seconds between the bar's redraws on a terminal (and at least between
# those `tick` forces while no episode ends, so the elapsed time moves).
_BAR_INTERVAL = 0.5
_TICK_INTERVAL = 1.0
# Episode events the live success rate is taken over.
_SUCCESS_WINDOW = 50


def _is_terminal(stream):
  isatty = getattr(stream, 'isatty', None)
  try:
    return bool(isatty and isatty())
  except ValueError:  # A closed stream.
    return False


class Progress:
  """The progress of a sweep's jobs over their learning episodes.

  Attributes:
    total: the sweep's learning episodes, those of resumed runs included.
    done: the episodes done, those of resumed runs included.
    bar: the tqdm bar, or None where plain lines are written.
  """

  def __init__(self, jobs, episodes, done_runs=0, file=None, plain=None,
               clock=time.monotonic, interval=PLAIN_INTERVAL, heartbeat=None,
               heartbeat_seconds=10.0, priors=None, workers=None,
               steps=None):
    """Shows the start of the progress of `jobs`.

    Args:
      jobs: the `launch.sweep.experiment.Job`s to run.
      episodes: learning episodes per run.
      done_runs: runs the workdir already holds (a resumed sweep): shown as
        done, not counted in the rate.
      file: where the bar or the plain lines go; default sys.stderr.
      plain: plain lines (True) or a bar (False); default: a bar only where
        `file` is a terminal.
      clock: seconds, for the rate and the plain lines' times (tests pass a
        fake one).
      interval: seconds between plain lines.
      heartbeat: optional; called at most every `heartbeat_seconds` while
        the jobs run (the driver marks its launch alive with it).
      priors: {job key: its prior seconds} (`launch.sweep.costs.priors`);
        without them the ETA waits for a job's own rate.
      workers: jobs that run at once; None: as many as have been seen.
      steps: {job key: its control steps} (`launch.sweep.costs.steps`):
        a job with them is timed by its steps, whose rate holds through a
        job (a job's first episodes run to the time limit, its last end
        early at the goal), others by their episodes.
    """
    self._file = sys.stderr if file is None else file
    self._plain = not _is_terminal(self._file) if plain is None else plain
    self._clock = clock
    self._interval = interval
    self._expected = {}
    for job in jobs:
      self._expected[job.key] = (self._expected.get(job.key, 0)
                                 + len(job.seeds) * episodes)
    self._reported = dict.fromkeys(self._expected, 0)
    self._order = []  # The jobs with episodes, in the order they started.
    self._started = set()  # The jobs whose start event came,
    self._finished = set()  # and those done.
    self._heartbeat, self._beat_every = heartbeat, heartbeat_seconds
    self._last_beat = -float('inf')
    self._initial = done_runs * episodes
    self.total = self._initial + sum(self._expected.values())
    self.done = self._initial
    # What the ETA times each job by: its steps where known, else episodes.
    self._work_total = {k: (steps or {}).get(k) or self._expected[k]
                        for k in self._expected}
    self._by_steps = {k for k in self._expected if (steps or {}).get(k)}
    self._work = dict.fromkeys(self._expected, 0.0)
    self._eta = eta_lib.Estimator(self._work_total, priors or {}, workers)
    self._methods = {job.key: getattr(job, 'method', job.key) for job in jobs}
    # Each job's last episode events, for its live success: one figure per
    # job (a blend of jobs jumps whenever one starts).
    self._recent = {}
    self._last_done = None  # The job that finished last.
    self._start = clock()
    self._last_line = None  # When the last plain line was written,
    self._line_done = None  # and the episodes it showed.
    self._last_tick = self._start
    self._eta_shown = False
    self._eta_text = (-float('inf'), '')
    self.bar = None
    if self._plain:
      self._write_line()
    else:
      self.bar = tqdm.tqdm(total=self.total, initial=self._initial,
                           desc='episodes', dynamic_ncols=True,
                           bar_format=_FORMAT, file=self._file,
                           mininterval=_BAR_INTERVAL)
      self.bar.set_postfix_str(self._postfix(), refresh=True)

  def elapsed(self):
    """Seconds since the sweep started."""
    return self._clock() - self._start

  def eta(self):
    """Seconds left (`launch.sweep.eta`); None while nothing is known."""
    return self.eta_estimate()[0]

  def eta_estimate(self):
    """`(seconds left or None, grounded)`: grounded once a job has been
    measured on this machine, not on the priors alone."""
    return self._eta.eta(self._clock(), self._methods.get)

  def eta_text(self):
    """`eta 12:30`, `eta ~12:30` while it rests on the priors alone, or
    `eta ?`."""
    seconds, grounded = self.eta_estimate()
    if seconds is None:
      return 'eta ?'
    return ('eta ' + ('' if grounded else '~')
            + tqdm.tqdm.format_interval(seconds))

  def success(self, key=None):
    """Job `key`'s success rate over its last episodes (None before any);
    without `key`, the list of the running jobs' in the order they started
    (with none running, the last finished job's)."""
    if key is not None:
      recent = self._recent.get(key, ())
      n = sum(e for e, _ in recent)
      return sum(s for _, s in recent) / n if n else None
    keys = [k for k in self._order if k not in self._finished]
    rates = [r for r in map(self.success, keys) if r is not None]
    if not rates and self._last_done is not None:
      rates = [r for r in [self.success(self._last_done)] if r is not None]
    return rates

  def _postfix(self, cached=False):
    parts = []
    rates = self.success()
    if rates:
      parts.append('success ' + ' / '.join(f'{r:.2f}' for r in rates))
    # A bar's per-event postfix reuses the ETA of the last _BAR_INTERVAL s
    # (a sweep of a hundred jobs takes ms to estimate, at every event).
    now = self._clock()
    if not cached or now - self._eta_text[0] >= _BAR_INTERVAL:
      self._eta_text = (now, self.eta_text())
    parts.append(self._eta_text[1])
    return ', '.join(parts)

  def line(self):
    """The plain line of the progress now, e.g.
    `episodes:  50% 1515/3000 ep [00:18, success 0.51, eta 00:17]`."""
    percent = 100.0 * self.done / self.total if self.total else 100.0
    return (f'episodes: {percent:3.0f}% {self.done}/{self.total} ep '
            f'[{tqdm.tqdm.format_interval(self.elapsed())}, '
            f'{self._postfix()}]')

  def _write_line(self):
    self._file.write(self.line() + '\n')
    self._file.flush()
    self._last_line = self._clock()
    self._line_done = self.done

  def _maybe_write_line(self):
    """A plain line if one is due: the first with an ETA measured here, or
    `interval` seconds after the last."""
    first_eta = not self._eta_shown and self.eta_estimate()[1]
    if first_eta or self._clock() - self._last_line >= self._interval:
      self._eta_shown = self._eta_shown or first_eta
      self._write_line()

  def add(self, episodes, successes, key=None, steps=None):
    """`episodes` learning episodes of job `key` ended, `successes` of them
    at the goal, in `steps` control steps (None: not known).

    A job's episodes are counted up to its number of them: an event that
    comes after its job was done (a queue drained late) adds nothing. A
    job's first event, `(key, 0, 0, 0)`, comes as it starts training (one
    with episodes, from a job that sent no start, dates its start to the
    sweep's). A job's second start means that it started again (a Ray task
    retried after its worker was lost): its episodes count afresh, from
    those its checkpoint holds, which its next event brings.
    """
    self._beat()
    if key in self._expected and (episodes == 0 or key not in self._started):
      if key in self._started:
        self._uncount(key)
      self._started.add(key)
      self._eta.start(key, self._clock() if episodes == 0 else self._start)
    if key in self._expected:
      episodes = min(episodes, self._expected[key] - self._reported[key])
      self._reported[key] += episodes
      if episodes > 0:  # From its first episodes (a resumed job's, those
        # its checkpoint holds, which were not made now) on.
        self._count_work(key, episodes, steps)
    if episodes <= 0:
      return
    self.done += episodes
    if key not in self._order:
      self._order.append(key)
    self._recent[key] = (self._recent.get(key, []) + [(episodes, successes)]
                         )[-_SUCCESS_WINDOW:]
    if self._plain:
      self._maybe_write_line()
    else:
      # The bar redraws at most every _BAR_INTERVAL s (a refresh per event
      # would redraw it every few episodes).
      self.bar.set_postfix_str(self._postfix(cached=True), refresh=False)
      self.bar.update(episodes)

  def _beat(self):
    if self._heartbeat and self._clock() - self._last_beat >= self._beat_every:
      self._last_beat = self._clock()
      self._heartbeat()

  def in_progress(self):
    """{job key: its episodes counted so far} of the jobs started and not
    done (those a stop cuts short)."""
    return {k: self._reported[k] for k in self._started - self._finished}

  def _count_work(self, key, episodes, steps):
    total = self._work_total[key]
    if key in self._by_steps and self._reported[key] >= self._expected[key]:
      self._work[key] = total  # Its last episode: done, whatever its steps.
    elif key in self._by_steps:
      known = steps is not None
      if not known:  # Unknown: at the job's steps per episode.
        steps = episodes * total / self._expected[key]
      self._work[key] += steps
      if known and self._work[key] >= 0.995 * total:
        # More steps than its prior with episodes left: timed by its
        # episodes from now on.
        self._by_steps.discard(key)
        self._work_total[key] = self._expected[key]
        self._eta.retime(key, self._expected[key])
    if key not in self._by_steps:
      self._work[key] = self._reported[key]
    self._eta.count(key, self._work[key], self._clock())

  def _uncount(self, key):
    self._recent.pop(key, None)
    self._work[key] = 0.0
    lost, self._reported[key] = self._reported[key], 0
    self.done -= lost
    if self.bar is not None:
      self.bar.update(-lost)

  def tick(self):
    """Called now and then while the executor waits: keeps the elapsed time
    and the ETA moving, and the plain lines coming, while no episode ends."""
    now = self._clock()
    if now - self._last_tick < _TICK_INTERVAL:
      return
    self._last_tick = now
    self._beat()
    if self._plain:
      self._maybe_write_line()
    else:
      self.bar.set_postfix_str(self._postfix(), refresh=True)

  def job_done(self, job, message, seconds=None):
    """Counts all of `job`'s episodes as done (those its events did not
    bring yet), its `seconds` of wall time in this machine's speed, and
    prints `message` to stdout (above the bar)."""
    self._finished.add(job.key)
    self._eta.finish(job.key, seconds)
    self._last_done = job.key
    missing = self._expected.get(job.key, 0) - self._reported.get(job.key, 0)
    if missing > 0:
      self._reported[job.key] += missing
      self.done += missing
      if self.bar is not None:
        self.bar.update(missing)
    if self._plain:
      print(message, flush=True)
      self._write_line()
    else:
      self.bar.write(message)
      self.bar.set_postfix_str(self._postfix(), refresh=True)

  def close(self):
    """Shows the last state (a bar left on screen, or a last plain line)."""
    if self._plain:
      if self.done != self._line_done:
        self._write_line()
    else:
      self.bar.set_postfix_str(self._postfix(), refresh=False)
      self.bar.close()


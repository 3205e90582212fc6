"""The progress of a sweep: learning episodes, live success, and an ETA.

The executors feed `Progress` the learning episodes of the running jobs as
they end (`add`, from `launch.sweep.jobs.run_job`'s progress queue; a Ray
task's through `Batched`, every few seconds), each finished job
(`job_done`), and a `tick` now and then while they wait. The ETA is the
episodes left at the rate of the episodes done since the first job started
training (its `(key, 0, 0)` event; the workers' start-up before it would
weigh on the rate as if it were training): with several workers that rate
holds the parallelism, and it is known `SETTLE` s after the first start.
Runs a resumed workdir already holds count in the bar but not in the rate
(they were not made now). The live success is each running job's own, over
its last episode events (`success 0.53 / 0.41`, in the order the jobs
started), or, between jobs, the last finished job's: a blend of jobs
would jump whenever a fresh job starts at 0.

The rate is a rough one early on (the first episodes run to the time limit
and later ones end at the goal, so it over-estimates at first) and turns
optimistic at the end of a sweep whose last job runs alone on one worker.

Where stderr is a terminal the bar is redrawn in place; elsewhere (a file, a
batch scheduler's log) a redraw per event would fill the file with hundreds
of KB of them, so a plain line is written instead: once at the start, once
the ETA is first known, at each finished job, every `PLAIN_INTERVAL`
seconds, and at the end. The `finished JOB in N s` lines go to stdout in
both cases.
"""

import sys
import time

import tqdm

_FORMAT = ('{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} ep '
           '[{elapsed}{postfix}]')

# Seconds between the plain lines written where stderr is not a terminal.
PLAIN_INTERVAL = 60.0
# Seconds of training before an ETA is shown: the rate of the first few
# episodes (one run that reached the goal at once) says next to nothing.
SETTLE = 10.0
# Seconds between the bar's redraws on a terminal (and at least between
# those `tick` forces while no episode ends, so the elapsed time moves).
_BAR_INTERVAL = 0.5
_TICK_INTERVAL = 1.0
# Episode events the live success rate is taken over.
_SUCCESS_WINDOW = 50


def eta_seconds(elapsed, done, total):
  """Seconds left if the rest of `total` goes at the rate `done` went.

  Args:
    elapsed: seconds spent on `done`.
    done: the work done in `elapsed` (episodes, or any other measure).
    total: all the work, `done` included.

  Returns:
    None while nothing is done (no rate to go by).
  """
  if done <= 0:
    return None
  return elapsed * max(total - done, 0.0) / done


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
               heartbeat_seconds=10.0):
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
    # Each job's last episode events, for its live success: one figure per
    # job (a blend of jobs jumps whenever one starts).
    self._recent = {}
    self._last_done = None  # The job that finished last.
    self._start = clock()
    self._rate_start = None  # When the first job started training.
    self._last_line = None  # When the last plain line was written,
    self._line_done = None  # and the episodes it showed.
    self._last_tick = self._start
    self._eta_shown = False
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
    """Seconds left at the rate of the episodes done since the first job
    started; None before the first episode or `SETTLE` seconds."""
    if self._rate_start is None:
      return None
    elapsed = self._clock() - self._rate_start
    if elapsed < SETTLE:
      return None
    return eta_seconds(elapsed, self.done - self._initial,
                       self.total - self._initial)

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

  def _postfix(self):
    parts = []
    rates = self.success()
    if rates:
      parts.append('success ' + ' / '.join(f'{r:.2f}' for r in rates))
    eta = self.eta()
    parts.append('eta ' + ('?' if eta is None else
                           tqdm.tqdm.format_interval(eta)))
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
    """A plain line if one is due: the first with an ETA, or `interval`
    seconds after the last."""
    first_eta = not self._eta_shown and self.eta() is not None
    if first_eta or self._clock() - self._last_line >= self._interval:
      self._eta_shown = self._eta_shown or first_eta
      self._write_line()

  def add(self, episodes, successes, key=None):
    """`episodes` learning episodes of job `key` ended, `successes` of them
    at the goal.

    A job's episodes are counted up to its number of them: an event that
    comes after its job was done (a queue drained late) adds nothing. The
    first event starts the rate's clock (a job's first, `(key, 0, 0)`,
    comes as it starts training; a first one with episodes, from a job
    that sent no start, falls back on the sweep's start). A job's second
    start means that it started again (a Ray task retried after its
    worker was lost): its episodes count afresh, from those its
    checkpoint holds, which its next event brings.
    """
    if self._rate_start is None:
      self._rate_start = self._clock() if episodes == 0 else self._start
    self._beat()
    if episodes == 0 and key in self._expected:
      if key in self._started:
        self._uncount(key)
      self._started.add(key)
    if key in self._expected:
      episodes = min(episodes, self._expected[key] - self._reported[key])
      self._reported[key] += episodes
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
      self.bar.set_postfix_str(self._postfix(), refresh=False)
      self.bar.update(episodes)

  def _beat(self):
    if self._heartbeat and self._clock() - self._last_beat >= self._beat_every:
      self._last_beat = self._clock()
      self._heartbeat()

  def in_progress(self):
    """{job key: its episodes counted so far} of the jobs started and not
    done (those a stop cuts short)."""
    return {k: self._reported[k] for k in self._started - self._finished}

  def _uncount(self, key):
    self._recent.pop(key, None)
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

  def job_done(self, job, message):
    """Counts all of `job`'s episodes as done (those its events did not
    bring yet) and prints `message` to stdout (above the bar)."""
    if self._rate_start is None:  # No event came: the sweep's start.
      self._rate_start = self._start
    self._finished.add(job.key)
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


class Batched:
  """A progress queue for a job far from the driver (a Ray task): sums its
  events and puts them to `queue` (with `put_nowait_batch`, as Ray's queue
  actor has) at most every `interval` seconds, the first at once; one
  remote call per event would cost the job a round trip every few episodes.

  The last events may never be sent (nothing tells it its job ended):
  `Progress.job_done` counts them when the job's result comes.
  """

  def __init__(self, queue, interval=2.0, clock=time.monotonic):
    self._queue = queue
    self._interval = interval
    self._clock = clock
    self._key = None
    self._episodes = self._successes = 0
    self._sent = None  # When the last batch was sent.

  def put(self, item):
    """Takes `(job key, episodes, successes)`, as `run_job` puts them."""
    self._key, episodes, successes = item
    self._episodes += episodes
    self._successes += successes
    now = self._clock()
    if self._sent is not None and now - self._sent < self._interval:
      return
    self._sent = now
    try:
      self._queue.put_nowait_batch(
          [(self._key, self._episodes, self._successes)])
    except Exception:  # pylint: disable=broad-except
      return  # The driver is gone or going: no reason to fail the job.
    self._episodes = self._successes = 0

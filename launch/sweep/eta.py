"""A sweep's ETA: what each job costs, and the schedule of what is left.

Jobs differ in cost (on insert4, a PTF job takes about twice a PPO job, a
job on SMP seven times), so the episodes left at the sweep's rate say little
while the cheap jobs run first. Instead:

- **Priors** (`launch.sweep.costs`): each job's seconds on the machine that
  made the references, from its reference cell, or PPO's times the
  method's cost ratio, or a rough cost from its arm and network.
- **This machine's speed** (`Estimator`): each finished job's wall time,
  and each running job's forecast, says how much slower or faster than its
  prior this machine is (per method where the method was seen, finished
  jobs first, else over all jobs). A running job's forecast, once it has
  run `GROUND` seconds: its work left (control steps where its reference
  gives them, else episodes) at its own rate over its last
  `WINDOW` seconds, plus the lag of its slowest run (`lag_left`), blended
  with its prior at the speed measured in the share of its work not done
  (its rate early on is that of 15 s of noisy first episodes).
- **The schedule** (`schedule`): the running jobs hold their workers for
  their seconds left; each pending job, in the order the executor takes them,
  goes to the first worker free. The ETA is the time the last one ends.

Until a job has been measured here, the ETA rests on the priors alone and is
shown as `eta ~MM:SS` (the references' machine may be faster or slower).
What it leaves out: the report and figures at the end (a few seconds), and
the speed-up of a job that runs alone at the end of a sweep. How true it is:
`python -m benchmarks.eta` (docs/performance.md, "The ETA").
"""

import bisect
import functools
import heapq
import statistics

# Seconds a running job must have run (since its first episodes) before its
# own rate counts: its first episodes end together, at the time limit.
GROUND = 15.0
# Seconds of a running job's latest progress its rate is taken over: its
# episodes shorten as it learns, so its rate of late is the better guide.
WINDOW = 60.0
# How far a job's slowest run lags its mean run, as a share of the job's
# time (`lag_left`): the last 1% of a job's episodes took 3-14 s of its
# 110-220 s on the main job's recorded timeline (benchmarks/eta.py), 5-7
# times the rate of the rest, and the records' slowest run took 3-8% more
# steps than their mean; 0.05 fitted that timeline best (its mean error
# -1%, against -6% with no lag, before the blend with the priors).
LAG = 0.05
# Seconds between the samples of a job's count kept for its rate.
_SAMPLE = 0.5


def lag_left(naive, lag):
  """Seconds left of a job whose episodes at its rate take `naive` s, when
  its slowest run lags its mean run by `lag` s.

  A job ends with its slowest run (the runs that are done wait, frozen, in
  the batch). With the runs' leads spread evenly over +-`lag` about the
  mean run's: while every run has episodes left, the slowest needs `naive`
  + `lag`; once the first are done, the episodes left, R, sit in the
  slowest runs, and they need 2 sqrt(lag x naive) (R grows with the square
  of the slowest run's time left). The two meet at `naive` = `lag`.
  """
  if naive >= lag:
    return naive + lag
  return 2.0 * (lag * naive) ** 0.5


def schedule(left, pending, workers):
  """Seconds until the last job ends.

  Args:
    left: the running jobs' seconds left; each holds a worker until then.
    pending: the jobs not started, their seconds, in the order the executor
      takes them.
    workers: how many jobs run at once.

  Returns:
    The finish time of the last job; each pending job goes to the worker
    that frees first (the executors' first-in first-out queue).
  """
  free = sorted(left)[-workers:] if left else []
  free = free + [0.0] * (workers - len(free))
  heapq.heapify(free)
  for seconds in pending:
    heapq.heappush(free, heapq.heappop(free) + seconds)
  return max(free) if free else 0.0


class Estimator:
  """Each job's progress over time, and the ETA of the sweep from it.

  Fed by `launch.sweep.progress.Progress`: `start` as a job starts training,
  `count` with its episodes so far, `finish` when its result came.
  """

  def __init__(self, totals, priors, workers=None):
    """Args:
      totals: {job key: its work in all, control steps or learning
        episodes (`Progress` says which)}, in the order the executor
        takes the jobs.
      priors: {job key: its prior seconds, or None}.
      workers: jobs that run at once; None: as many as were seen running.
    """
    self._totals, self._priors = dict(totals), dict(priors)
    self._workers = workers
    self._samples = {}  # key: [(time, episodes counted)] since it started.
    self._started, self._finished = {}, {}  # key: time; key: wall seconds.
    self._most_running = 1

  def start(self, key, now):
    """Job `key` started training (again: its samples start afresh)."""
    self._started[key] = now
    self._samples[key] = []
    running = sum(k not in self._finished for k in self._started)
    self._most_running = max(self._most_running, running)

  def count(self, key, episodes, now):
    """Job `key` has `episodes` counted at `now` (those its checkpoint held
    among them: its rate is taken from its first count on)."""
    samples = self._samples.get(key)
    if samples is None:
      return
    # One sample per `_SAMPLE` s after its first (its events come every few
    # episodes: thousands a minute, and the ETA is read at each).
    if len(samples) > 1 and now - samples[-2][0] < _SAMPLE:
      samples[-1] = (now, episodes)
    else:
      samples.append((now, episodes))

  def retime(self, key, total):
    """Job `key` is counted in another measure from now on, `total` of it
    in all: its samples start afresh."""
    self._totals[key] = total
    self._samples[key] = []

  def finish(self, key, seconds=None):
    """Job `key` is done, in `seconds` of wall time (None: unknown)."""
    self._finished[key] = seconds

  def _rate(self, key, now):
    """The job's episodes per second over about its last `WINDOW` s, and the
    seconds that rate is over; None before `GROUND` s."""
    samples = self._samples.get(key) or []
    if not samples or now - samples[0][0] < GROUND:
      return None
    # The last sample at least WINDOW s old, or the first.
    i = bisect.bisect_right(samples, (now - WINDOW, float('inf'))) - 1
    t0, e0 = samples[max(i, 0)]
    done = samples[-1][1] - e0
    return (done / (now - t0), now - t0) if done > 0 else None

  def _speeds(self, running):
    """[(key, seconds here / prior seconds, weight)] of the jobs measured,
    from `running`, {key: `_measured`} of the running jobs."""
    out = []
    for key, seconds in self._finished.items():
      if seconds and self._priors.get(key):
        out.append((key, seconds / self._priors[key], seconds))
    for key, measured in running.items():
      if measured and self._priors.get(key):
        out.append((key, measured[1] / self._priors[key], measured[2]))
    return out

  def _measured(self, key, now):
    """(seconds left, seconds in all, seconds measured) of a running job
    with a rate; None without one.

    Its seconds in all: those since it started, its seconds left, and for
    the episodes of its first count (a resumed job's checkpoint), the time
    they took at its rate here.
    """
    rate = self._rate(key, now)
    if not rate:
      return None
    samples = self._samples[key]
    (t1, e1), last = samples[0], samples[-1][1]
    # Before its first count: the time since its start (a fresh job's first
    # episodes), or its checkpoint's episodes at its rate here.
    before = max(t1 - self._started[key],
                 e1 * (now - t1) / (last - e1) if last > e1 else 0.0)
    left = lag_left(max(self._totals[key] - last, 0) / rate[0],
                    LAG * (before + (now - t1)
                           + (self._totals[key] - last) / rate[0]))
    return left, before + (now - t1) + left, rate[1]

  def eta(self, now, method_of=lambda key: key):
    """`(seconds left, grounded)`; `(None, False)` where nothing is known.

    Args:
      now: the clock's time.
      method_of: the method of a job key (jobs of one method share their
        speed against their priors).
    """
    running = {k: self._measured(k, now) for k in self._started
               if k not in self._finished}
    speeds = self._speeds(running)
    # A job measured here: a running one's own rate, or a finished one's
    # wall time.
    grounded = any(self._finished.values()) or any(running.values())

    @functools.cache
    def method_speed(method):
      # A finished job's time is exact, a running one's a forecast: the
      # finished jobs of its method, else its running ones, else all the
      # finished jobs, else all the running ones.
      for same in (True, False):
        for done in (True, False):
          sws = [(s, w) for k, s, w in speeds
                 if (k in self._finished) == done
                 and (not same or method_of(k) == method)]
          if sws:
            return sum(s * w for s, w in sws) / sum(w for _, w in sws)
      return 1.0

    def speed(key):
      return method_speed(method_of(key))

    # A job whose prior is unknown costs what the measured ones cost.
    measured = [m[1] for m in running.values() if m]
    measured += [s for s in self._finished.values() if s]
    typical = statistics.mean(measured) if measured else None

    def cost(key):
      if self._priors.get(key):
        return speed(key) * self._priors[key]
      return typical

    def blend(key, measured, done):
      # A job's own rate says little early on (its first episodes run to
      # the time limit, and 15 s of them are noisy): its prior at the speed
      # measured counts for the share of its work not done.
      if not self._priors.get(key):
        return measured[0]
      by_prior = max(cost(key) - (measured[1] - measured[0]), 0.0)
      return done * measured[0] + (1 - done) * by_prior

    left = []
    for key, measured in running.items():
      last = self._samples[key][-1][1] if self._samples[key] else 0
      rest = max(self._totals[key] - last, 0)
      if rest == 0:  # Its result is on its way.
        left.append(0.0)
      elif measured:
        left.append(blend(key, measured, last / self._totals[key]))
      elif cost(key) is None:
        return None, False
      else:
        left.append(cost(key) * rest / self._totals[key])
    pending = [cost(k) for k in self._totals
               if k not in self._started and k not in self._finished]
    if any(c is None for c in pending):
      return None, False
    if self._workers is None and not self._started and not self._finished:
      return None, False  # How many run at once is seen as they start.
    workers = self._workers or self._most_running
    return schedule(left, pending, workers), grounded


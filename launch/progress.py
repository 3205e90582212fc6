"""The progress bar of a sweep: learning episodes, live success, and an ETA.

tqdm's own remaining-time estimate extrapolates the episode rate, which is
far off early in a sweep (early episodes run to the time limit, later ones
end at the goal; jobs differ in cost). The ETA shown here is made from the
jobs' estimated costs (`experiment.Job.estimated_cost`) once a job has
finished, and is not shown before.
"""

import time

import tqdm

_FORMAT = ('{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} ep '
           '[{elapsed}{postfix}]')


def eta_seconds(elapsed, done_cost, total_cost):
  """Seconds left if the rest runs at the cost rate of the finished jobs.

  Returns:
    None before any job has finished (no rate to go by).
  """
  if done_cost <= 0:
    return None
  return elapsed * max(total_cost - done_cost, 0.0) / done_cost


class Progress:
  """A progress bar over the learning episodes of a sweep's jobs."""

  def __init__(self, jobs, episodes):
    self._total_cost = sum(j.estimated_cost for j in jobs)
    self._done_cost = 0.0
    self._start = time.time()
    self._recent = []
    self._success = None
    self.bar = tqdm.tqdm(total=sum(len(j.seeds) for j in jobs) * episodes,
                         desc='episodes', dynamic_ncols=True,
                         bar_format=_FORMAT)
    self._show()

  def _show(self):
    parts = []
    if self._success is not None:
      parts.append(f'success {self._success:.2f}')
    eta = eta_seconds(time.time() - self._start, self._done_cost,
                      self._total_cost)
    parts.append('eta ' + ('?' if eta is None else
                           tqdm.tqdm.format_interval(eta)))
    self.bar.set_postfix_str(', '.join(parts), refresh=True)

  def add(self, episodes, successes):
    """`episodes` learning episodes ended, `successes` of them at the goal."""
    self.bar.update(episodes)
    self._recent = (self._recent + [(episodes, successes)])[-50:]
    n = sum(e for e, _ in self._recent)
    if n:
      self._success = sum(s for _, s in self._recent) / n
    self._show()

  def job_done(self, job, message):
    """Counts `job`'s cost as done and prints `message` above the bar."""
    self._done_cost += job.estimated_cost
    self.bar.write(message)
    self._show()

  def close(self):
    self.bar.close()

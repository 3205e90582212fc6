"""Interquartile mean and stratified-bootstrap confidence intervals.

The definitions of rliable (Agarwal et al., "Deep RL at the Edge of the
Statistical Precipice", NeurIPS 2021): the IQM is the mean of the middle 50%
of the runs' scores (`scipy.stats.trim_mean(x, 0.25)`), and its 95% interval
is the percentile interval of the IQM over bootstrap resamples that draw
runs with replacement within each task (stratified by task). Written here
with numpy/scipy because rliable 1.2.0 fails to import against pandas 3.
"""

import numpy as np
from scipy import stats


def iqm(scores) -> float:
  """Interquartile mean of all scores ([runs] or [runs, tasks])."""
  return float(stats.trim_mean(np.asarray(scores, dtype=np.float64).ravel(),
                               0.25))


def stratified_bootstrap_ci(scores, statistic=iqm, reps=2000, confidence=0.95,
                            seed=0):
  """Percentile bootstrap interval of `statistic` over runs, per task.

  Args:
    scores: [runs] or [runs, tasks]; runs are resampled with replacement
      independently in every task column.
    statistic: maps a [runs, tasks] array to a float.
    reps: bootstrap resamples.
    confidence: the interval's coverage.
    seed: the resampling RNG's seed (the interval is deterministic).

  Returns:
    (lo, hi).
  """
  scores = np.asarray(scores, dtype=np.float64)
  if scores.ndim == 1:
    scores = scores[:, None]
  runs, tasks = scores.shape
  if runs < 1:
    raise ValueError('Need at least one run.')
  rng = np.random.default_rng(seed)
  idx = rng.integers(0, runs, size=(reps, runs, tasks))
  resampled = np.take_along_axis(scores[None], idx, axis=1)
  values = np.array([statistic(r) for r in resampled])
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(values, [alpha, 1 - alpha])
  return float(lo), float(hi)


def iqm_difference(scores_a, scores_b, reps=2000, confidence=0.95, seed=0):
  """IQM(a) - IQM(b) with a percentile bootstrap interval.

  The runs of two methods are independent samples, so each bootstrap
  resample draws a's runs and b's runs with replacement, separately.

  Args:
    scores_a, scores_b: [runs] per-run scores of two methods on one task.
    reps, confidence, seed: as `stratified_bootstrap_ci`.

  Returns:
    (difference, lo, hi).
  """
  a = np.asarray(scores_a, dtype=np.float64).ravel()
  b = np.asarray(scores_b, dtype=np.float64).ravel()
  if not len(a) or not len(b):
    raise ValueError(f'Need runs of both methods, got {len(a)} and {len(b)}.')
  rng = np.random.default_rng(seed)
  ra = a[rng.integers(0, len(a), size=(reps, len(a)))]
  rb = b[rng.integers(0, len(b), size=(reps, len(b)))]
  diffs = (stats.trim_mean(ra, 0.25, axis=1)
           - stats.trim_mean(rb, 0.25, axis=1))
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(diffs, [alpha, 1 - alpha])
  return iqm(a) - iqm(b), float(lo), float(hi)


def stratified_mean_diff(a_by_task, b_by_task, reps=2000, confidence=0.95,
                         seed=0, paired=False):
  """Task-averaged mean of a minus that of b, with a stratified bootstrap.

  As the paper's tables: each task's value is the mean over its runs, and
  the tasks are averaged with equal weight. Every resample draws runs with
  replacement within each task: each method's independently, or, `paired`,
  the same run indices for both (runs k of the two methods share a seed,
  so their environments' draws are the same: the differences of paired
  runs are resampled).

  Args:
    a_by_task, b_by_task: one [runs] array per task, in the same task order
      (and, `paired`, the same runs in the same order).

  Returns:
    (difference, lo, hi).

  Raises:
    ValueError: for other tasks, a task without runs, or, `paired`, a task
      whose two methods have other numbers of runs.
  """
  if len(a_by_task) != len(b_by_task) or not len(a_by_task):
    raise ValueError(f'Need the same tasks for both, got {len(a_by_task)} '
                     f'and {len(b_by_task)}.')
  a_by_task = [np.asarray(a, dtype=np.float64) for a in a_by_task]
  b_by_task = [np.asarray(b, dtype=np.float64) for b in b_by_task]
  if any(not len(x) for x in a_by_task + b_by_task):
    raise ValueError('A task has no runs.')
  if paired and any(len(a) != len(b) for a, b in zip(a_by_task, b_by_task,
                                                      strict=True)):
    raise ValueError('A paired bootstrap needs the same runs of both methods '
                     f'per task, got {[len(a) for a in a_by_task]} and '
                     f'{[len(b) for b in b_by_task]}.')
  rng = np.random.default_rng(seed)
  diffs = np.zeros(reps)
  for a, b in zip(a_by_task, b_by_task, strict=True):
    idx_a = rng.integers(0, len(a), (reps, len(a)))
    idx_b = idx_a if paired else rng.integers(0, len(b), (reps, len(b)))
    diffs += a[idx_a].mean(1) - b[idx_b].mean(1)
  diffs /= len(a_by_task)
  point = (np.mean([np.mean(a) for a in a_by_task])
           - np.mean([np.mean(b) for b in b_by_task]))
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(diffs, [alpha, 1 - alpha])
  return float(point), float(lo), float(hi)


MIN_RUNS = 5  # A bootstrap interval over fewer runs is too narrow to trust.


def verdict(lo, hi, runs_a, runs_b) -> str:
  """'better' / 'worse' where the interval excludes 0, else no difference.

  Below `MIN_RUNS` runs on either side there is no verdict: a percentile
  bootstrap over 1 or 2 runs collapses to (nearly) a point.
  """
  if min(runs_a, runs_b) < MIN_RUNS:
    return f'too few runs for a verdict ({runs_a} vs {runs_b}; need {MIN_RUNS})'
  if lo > 0:
    return 'better'
  if hi < 0:
    return 'worse'
  return f'no difference at {runs_a} vs {runs_b} runs'

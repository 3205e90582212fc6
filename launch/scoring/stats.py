"""Interquartile mean and stratified-bootstrap confidence intervals.

The definitions of rliable (Agarwal et al., "Deep RL at the Edge of the
Statistical Precipice", NeurIPS 2021): the IQM is the mean of the middle 50%
of the runs' scores (`scipy.stats.trim_mean(x, 0.25)`), and its 95% interval
is the percentile interval of the IQM over bootstrap resamples that draw
runs with replacement within each task (stratified by task). Written here
with numpy because rliable 1.2.0 fails to import against pandas 3; the
trimmed mean is scipy's own steps in numpy (`trim_mean`, equal to
scipy.stats.trim_mean bit for bit: tests/test_stats.py), so that the
judging commands do not pay scipy.stats' import (about a second).
"""

import functools

import numpy as np


def trim_mean(a, proportion, axis=0):
  """`scipy.stats.trim_mean(a, proportion, axis)` for a numpy array, by
  scipy's steps: cut int(proportion n) from each end along `axis` with one
  partition, then the mean of what is left."""
  a = np.asarray(a)
  n = a.shape[axis]
  low = int(proportion * n)
  high = n - low
  if low > high:
    raise ValueError(f'Proportion too big: {proportion!r}.')
  kept = [slice(None)] * a.ndim
  kept[axis] = slice(low, high)
  return np.mean(np.partition(a, (low, high - 1), axis)[tuple(kept)],
                 axis=axis)


def iqm(scores) -> float:
  """Interquartile mean of all scores ([runs] or [runs, tasks])."""
  return float(trim_mean(np.asarray(scores, dtype=np.float64).ravel(), 0.25))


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
  if statistic is iqm:
    values = _iqm_rows_exact(resampled.reshape(reps, -1))
  else:
    values = np.array([statistic(r) for r in resampled])
  return percentile_interval(values, confidence)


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
  diffs = trim_mean(ra, 0.25, axis=1) - trim_mean(rb, 0.25, axis=1)
  return (iqm(a) - iqm(b),) + percentile_interval(diffs, confidence)


def check_paired_seeds(seeds_a, seeds_b, tasks=None):
  """Raises ValueError unless run k of a and of b share a seed, per task.

  A paired bootstrap resamples the differences of runs with the same index;
  they are a pair only where both ran under the same seed.

  Args:
    seeds_a, seeds_b: one [runs] list of seeds per task, in run order.
    tasks: the tasks' names, for the message (default: their positions).
  """
  tasks = list(tasks) if tasks is not None else list(range(len(seeds_a)))
  for task, sa, sb in zip(tasks, seeds_a, seeds_b, strict=True):
    if list(sa) != list(sb):
      raise ValueError(
          f'A paired bootstrap needs run k of both methods under one seed; '
          f'on {task} the seeds are {list(sa)} and {list(sb)}.')


def stratified_mean_diff(a_by_task, b_by_task, reps=2000, confidence=0.95,
                         seed=0, paired=False, seeds=None):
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
    seeds: with `paired`, (seeds of a, seeds of b), each one [runs] list per
      task; checked to match run by run (`check_paired_seeds`).

  Returns:
    (difference, lo, hi).

  Raises:
    ValueError: for other tasks, a task without runs, or, `paired`, a task
      whose two methods have other numbers of runs or other seeds.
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
  if paired and seeds is not None:
    check_paired_seeds(*seeds)
  rng = np.random.default_rng(seed)
  diffs = np.zeros(reps)
  for a, b in zip(a_by_task, b_by_task, strict=True):
    idx_a = rng.integers(0, len(a), (reps, len(a)))
    idx_b = idx_a if paired else rng.integers(0, len(b), (reps, len(b)))
    diffs += a[idx_a].mean(1) - b[idx_b].mean(1)
  diffs /= len(a_by_task)
  point = (np.mean([np.mean(a) for a in a_by_task])
           - np.mean([np.mean(b) for b in b_by_task]))
  return (float(point),) + percentile_interval(diffs, confidence)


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


def percentile_interval(values, confidence):
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(values, [alpha, 1 - alpha])
  return float(lo), float(hi)


# rliable's default is 50,000 resamples; 10,000 keeps the board to seconds
# (a 95% bound's Monte Carlo error: about 0.1 of the interval's own SE).
REPS = 10_000


def _iqm_rows(x):
  """IQM of each row of [B, n]: `trim_mean(x, 0.25, axis=1)`'s cut
  (int(0.25 n) each side), by a sort, which is faster here than scipy's
  partition."""
  cut = int(0.25 * x.shape[1])
  return np.sort(x, axis=1)[:, cut:x.shape[1] - cut].mean(1)


def _iqm_rows_exact(x):
  """`iqm` of each row of [B, n], bit for bit, in one call instead of B:
  scipy's partition, then the mean of a contiguous copy of the middle."""
  n = x.shape[1]
  cut = int(0.25 * n)
  middle = np.partition(x, (cut, n - cut - 1), axis=1)[:, cut:n - cut]
  return np.ascontiguousarray(middle).mean(axis=1)


def task_arrays(by_task):
  groups = [np.asarray(x, dtype=np.float64).ravel() for x in by_task]
  if not groups or any(not len(g) for g in groups):
    raise ValueError('Need at least one run on every task.')
  return groups


@functools.lru_cache(maxsize=16)
def _bootstrap_indices(seed, reps, sizes):
  """[reps, sum(sizes)]: the run indices, into the tasks' runs pooled, of
  the stratified resamples drawn from `seed` (task by task, each within
  its own runs): the same for every row with those run counts, so drawn
  once and shared. Read-only."""
  rng = np.random.default_rng(seed)
  starts = np.cumsum((0,) + sizes[:-1])
  out = np.concatenate([rng.integers(0, n, (reps, n)) + a
                        for n, a in zip(sizes, starts, strict=True)], axis=1)
  out.flags.writeable = False
  return out


def bootstrap_iqms(by_task, reps=REPS, seed=0):
  """[reps] aggregate IQMs of the stratified resamples of `by_task` (one
  [runs] array per task), as `aggregate_iqm` draws them.

  A paired difference of two rows is the difference of their vectors (a
  paired resample draws the same run indices for both, and these are the
  indices `aggregate_iqm` draws), so a board that needs a row's interval
  and its differences from several others sorts each row's resamples once.
  Cached by the scores' bytes; read-only."""
  groups = task_arrays(by_task)
  return _bootstrap_iqms(tuple(g.tobytes() for g in groups), reps, seed)


@functools.lru_cache(maxsize=1024)
def _bootstrap_iqms(key, reps, seed):
  """`_iqm_rows` of the resamples, bit for bit (tests/test_stats.py), by
  ranks: int16 ranks of the pooled scores sort about 3x faster than the
  scores, and their middle reads back the same scores in the same order."""
  groups = [np.frombuffer(b, dtype=np.float64) for b in key]
  pooled = np.concatenate(groups)
  order = np.argsort(pooled, kind='stable')
  ranks = np.empty(len(pooled), np.int16 if len(pooled) < 2 ** 15 else int)
  ranks[order] = np.arange(len(pooled))
  boot = ranks[_bootstrap_indices(seed, reps, tuple(len(g) for g in groups))]
  boot.sort(axis=1)
  cut = int(0.25 * boot.shape[1])  # As `_iqm_rows`'.
  values = pooled[order][boot[:, cut:boot.shape[1] - cut]].mean(1)
  values.flags.writeable = False
  return values


def aggregate_iqm(by_task, reps=REPS, confidence=0.95, seed=0):
  """rliable's aggregate IQM, with its stratified-bootstrap interval.

  The IQM of every run's score of every task pooled (`metrics.
  aggregate_iqm` of a [runs, tasks] matrix: trimmed 25% each side over
  all runs x tasks); each resample draws runs with replacement within
  each task. Tasks with other run counts are pooled as they are (a task
  weighs by its runs), as rliable's matrix cannot hold them.

  Args:
    by_task: one [runs] array per task.

  Returns:
    (IQM, lo, hi).
  """
  groups = task_arrays(by_task)
  point = iqm(np.concatenate(groups))
  return (point,) + percentile_interval(bootstrap_iqms(groups, reps, seed),
                                        confidence)


def aggregate_iqm_difference(a_by_task, b_by_task, paired=True, seeds=None,
                             reps=REPS, confidence=0.95, seed=0):
  """Aggregate IQM of a minus that of b, with a stratified bootstrap.

  Paired, every resample draws the same run indices of both methods
  within each task (run k of each shares seed k: their environments'
  draws are the same), so the interval is that of a paired difference;
  unpaired, each method's runs are drawn independently.

  Args:
    a_by_task, b_by_task: one [runs] array per task, the same tasks.
    paired: resample paired runs.
    seeds: with `paired`, (seeds of a, seeds of b), each one [runs] list
      per task; checked to match run by run (`check_paired_seeds`).

  Returns:
    (difference, lo, hi).

  Raises:
    ValueError: for other tasks, a task without runs, or, `paired`, runs
      that do not pair (other counts, or other seeds).
  """
  a_groups, b_groups = task_arrays(a_by_task), task_arrays(b_by_task)
  if len(a_groups) != len(b_groups):
    raise ValueError(f'Need the same tasks for both, got {len(a_groups)} '
                     f'and {len(b_groups)}.')
  if paired:
    counts = ([len(a) for a in a_groups], [len(b) for b in b_groups])
    if counts[0] != counts[1]:
      raise ValueError('A paired bootstrap needs the same runs of both '
                       f'methods per task, got {counts[0]} and {counts[1]}.')
    if seeds is not None:
      check_paired_seeds(*seeds)
  if paired:
    # The same run indices for both, those `aggregate_iqm` draws.
    diffs = (bootstrap_iqms(a_groups, reps, seed)
             - bootstrap_iqms(b_groups, reps, seed))
  else:
    rng = np.random.default_rng(seed)
    boot_a, boot_b = [], []
    for a, b in zip(a_groups, b_groups, strict=True):
      boot_a.append(a[rng.integers(0, len(a), (reps, len(a)))])
      boot_b.append(b[rng.integers(0, len(b), (reps, len(b)))])
    diffs = (_iqm_rows(np.concatenate(boot_a, 1))
             - _iqm_rows(np.concatenate(boot_b, 1)))
  point = iqm(np.concatenate(a_groups)) - iqm(np.concatenate(b_groups))
  return (point,) + percentile_interval(diffs, confidence)

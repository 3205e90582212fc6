"""Interquartile mean and stratified-bootstrap confidence intervals.

The definitions of rliable (Agarwal et al., "Deep RL at the Edge of the
Statistical Precipice", NeurIPS 2021): the IQM is the mean of the middle 50%
of the runs' scores (`scipy.stats.trim_mean(x, 0.25)`), and its 95% interval
is the percentile interval of the IQM over bootstrap resamples that draw
runs with replacement within each task (stratified by task). Written here
with numpy/scipy because rliable 1.2.0 fails to import against pandas 3.
"""

import functools
import warnings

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
  if statistic is iqm:
    values = _iqm_rows_exact(resampled.reshape(reps, -1))
  else:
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


def _percentile_interval(values, confidence):
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(values, [alpha, 1 - alpha])
  return float(lo), float(hi)


# rliable's own default is 50,000 resamples; 10,000 keeps a board of ten
# methods to seconds on 2 cores, and the Monte Carlo error of a 95%
# percentile bound is then about 0.1 of the interval's own standard error.
REPS = 10_000


def _iqm_rows(x):
  """IQM of each row of [B, n]: `trim_mean(x, 0.25, axis=1)`'s cut
  (int(0.25 n) each side), by a sort, which is faster here than scipy's
  partition."""
  cut = int(0.25 * x.shape[1])
  return np.sort(x, axis=1)[:, cut:x.shape[1] - cut].mean(1)


def _iqm_rows_exact(x):
  """`iqm` of each row of [B, n], bit for bit: scipy's partition, then the
  mean of a contiguous copy of the middle (a strided view would be summed
  in another order, off by an ulp now and then), in one call instead of B
  (each resample's `trim_mean` call costs about 3 ms in scipy's wrapper)."""
  n = x.shape[1]
  cut = int(0.25 * n)
  middle = np.partition(x, (cut, n - cut - 1), axis=1)[:, cut:n - cut]
  return np.ascontiguousarray(middle).mean(axis=1)


def _task_arrays(by_task):
  groups = [np.asarray(x, dtype=np.float64).ravel() for x in by_task]
  if not groups or any(not len(g) for g in groups):
    raise ValueError('Need at least one run on every task.')
  return groups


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
  groups = _task_arrays(by_task)
  point = iqm(np.concatenate(groups))
  rng = np.random.default_rng(seed)
  boot = np.concatenate([g[rng.integers(0, len(g), (reps, len(g)))]
                         for g in groups], axis=1)
  return (point,) + _percentile_interval(_iqm_rows(boot), confidence)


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
  a_groups, b_groups = _task_arrays(a_by_task), _task_arrays(b_by_task)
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
  rng = np.random.default_rng(seed)
  boot_a, boot_b = [], []
  for a, b in zip(a_groups, b_groups, strict=True):
    idx_a = rng.integers(0, len(a), (reps, len(a)))
    idx_b = idx_a if paired else rng.integers(0, len(b), (reps, len(b)))
    boot_a.append(a[idx_a])
    boot_b.append(b[idx_b])
  diffs = (_iqm_rows(np.concatenate(boot_a, 1))
           - _iqm_rows(np.concatenate(boot_b, 1)))
  point = iqm(np.concatenate(a_groups)) - iqm(np.concatenate(b_groups))
  return (point,) + _percentile_interval(diffs, confidence)


def _resample_counts(rng, n, reps):
  """[reps, n]: how often each of n runs is drawn in each resample of n."""
  idx = rng.integers(0, n, (reps, n)) + n * np.arange(reps)[:, None]
  return np.bincount(idx.ravel(), minlength=reps * n).reshape(reps, n)


def probability_of_improvement(x_by_task, y_by_task, reps=REPS,
                               confidence=0.95, seed=0):
  """rliable's probability of improvement of X over Y, with an interval.

  P(X > Y) = mean over tasks of P(X_t > Y_t), where P(X_t > Y_t) is the
  chance that a run of X scores above a run of Y on task t (ties count
  half: the Mann-Whitney U statistic over n * m). The interval is rliable's
  stratified independent bootstrap: both methods' runs are resampled
  within each task, independently. A resample of n runs is a count of
  each run's draws, so its statistic is w^T K v / (n m) with K the fixed
  [n, m] matrix of pairwise wins (1, ties 0.5): exact, without
  materialising n * m comparisons per resample.

  Args:
    x_by_task, y_by_task: one [runs] array per task, the same tasks.

  Returns:
    (probability, lo, hi).
  """
  if len(x_by_task) != len(y_by_task) or not len(x_by_task):
    raise ValueError(f'Need the same tasks for both, got {len(x_by_task)} '
                     f'and {len(y_by_task)}.')
  xs, ys = _task_arrays(x_by_task), _task_arrays(y_by_task)
  counts = _improvement_counts(seed, reps, tuple(
      (len(x), len(y)) for x, y in zip(xs, ys, strict=True)))
  point, boot = 0.0, np.zeros(reps)
  for x, y, (w, v) in zip(xs, ys, counts, strict=True):
    wins = (x[:, None] > y[None]) + 0.5 * (x[:, None] == y[None])
    point += float(wins.mean())
    # w^T K v in float32 BLAS: every term is a multiple of 0.5 and the sum
    # is at most n * m * max(n, m) (160,000 for 20 runs), so every partial
    # sum is exact in float32's 24 bits, in any order: the same numbers as
    # the integer arithmetic, several times faster.
    wk = w @ wins.astype(np.float32)
    boot += np.einsum('ri,ri->r', wk, v).astype(np.float64) / (
        len(x) * len(y))
  n = len(x_by_task)
  return (point / n,) + _percentile_interval(boot / n, confidence)


@functools.lru_cache(maxsize=8)
def _improvement_counts(seed, reps, sizes):
  """Per task, the resample counts (w [reps, n], v [reps, m]) that
  `probability_of_improvement` draws for `sizes` ((n, m) per task) from
  `seed`, in its order (task by task, X's runs then Y's).

  The draws depend on the seed and the sizes alone, never on the scores,
  so every pair of a board with the same run counts draws the same ones:
  drawn once and shared, the matrix of P(X > Y) is the same, bit for bit,
  as drawn pair by pair, and the drawing (most of its time) is paid once.
  Read-only: the arrays are shared between calls.
  """
  rng = np.random.default_rng(seed)
  out = []
  for n, m in sizes:
    if n * m * max(n, m) >= 2 ** 23:
      raise ValueError(f'{n} and {m} runs are too many for the exact float32 '
                       'sums of probability_of_improvement (at most about 200 '
                       'runs a task).')
    w = _resample_counts(rng, n, reps).astype(np.float32)
    v = _resample_counts(rng, m, reps).astype(np.float32)
    w.flags.writeable = v.flags.writeable = False
    out.append((w, v))
  return tuple(out)


def performance_profile(by_task, thresholds):
  """The fraction of runs, over all tasks, whose score exceeds each
  threshold (rliable's performance profile; each task weighted equally).

  Args:
    by_task: one [runs] array per task.
    thresholds: [K] score levels.

  Returns:
    [K] fractions.
  """
  taus = np.asarray(thresholds, dtype=np.float64)
  return np.mean([(np.asarray(x, dtype=np.float64).ravel()[:, None]
                   > taus[None]).mean(0) for x in by_task], axis=0)


def performance_profile_band(by_task, thresholds, reps=REPS,
                             confidence=0.95, seed=0):
  """The profile's pointwise stratified-bootstrap interval, as rliable's
  `plot_utils.plot_performance_profiles` shades it: runs resampled within
  each task.

  Returns:
    (lo [K], hi [K]).
  """
  taus = np.asarray(thresholds, dtype=np.float64)
  rng = np.random.default_rng(seed)
  boot = np.zeros((reps, len(taus)))
  groups = _task_arrays(by_task)
  for g in groups:
    # Above each tau, per run, then the resampled runs' mean: [reps, K].
    above = (g[:, None] > taus[None]).astype(np.float64)
    boot += _resample_counts(rng, len(g), reps) @ above / len(g)
  boot /= len(groups)
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(boot, [alpha, 1 - alpha], axis=0)
  return lo, hi


# -- a critic against the returns it predicts (launch.sources_quality) ------

def returns_to_go(rewards, terminated, truncated, final_values, gamma):
  """Discounted returns-to-go along env trajectories, time first [T, ...].

  G_t = r_t + gamma * (0 if terminated_t; final_values_t if truncated_t;
  G_{t+1} otherwise), so episodes that follow each other in one env (after
  an auto-reset) stay apart. Steps of an episode that has not ended by T
  have no return: NaN.
  """
  rewards = np.asarray(rewards, dtype=np.float64)
  returns = np.full_like(rewards, np.nan)
  later = np.full(rewards.shape[1:], np.nan)
  for t in reversed(range(len(rewards))):
    # The critic's own target (eqs. 7, 15): nothing after a termination,
    # its V(final observation) after a truncation, else the episode's G.
    tail = np.where(terminated[t], 0.0,
                    np.where(truncated[t], final_values[t], later))
    returns[t] = later = rewards[t] + gamma * tail
  return returns


def explained_variance(returns, values):
  """1 - Var(G - V) / Var(G); NaN where the returns do not vary."""
  returns, values = np.asarray(returns), np.asarray(values)
  var = returns.var()
  return float(1.0 - (returns - values).var() / var) if var > 0 else np.nan


def rmse(returns, values):
  """Root mean squared error of V against G."""
  diff = np.asarray(returns) - np.asarray(values)
  return float(np.sqrt(np.mean(diff ** 2)))


def spearman(a, b):
  """Spearman's rank correlation; NaN where either side is constant."""
  with warnings.catch_warnings():
    warnings.simplefilter('ignore')  # scipy warns on a constant input.
    return float(stats.spearmanr(a, b)[0])


def summarise(per_run):
  """Mean, min and max over runs of the finite correlations (else None)."""
  valid = [r for r in per_run if np.isfinite(r)]
  mean, low, high = ((float(np.mean(valid)), min(valid), max(valid)) if valid
                     else (None, None, None))
  return {'spearman_mean': mean, 'spearman_min': low, 'spearman_max': high,
          'runs': len(per_run),
          'per_run': [r if np.isfinite(r) else None for r in per_run]}

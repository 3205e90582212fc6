"""Interquartile mean and stratified-bootstrap confidence intervals.

The definitions of rliable (Agarwal et al., "Deep RL at the Edge of the
Statistical Precipice", NeurIPS 2021): the IQM is the mean of the middle 50%
of the runs' scores (`scipy.stats.trim_mean(x, 0.25)`), and its 95% interval
is the percentile interval of the IQM over bootstrap resamples that draw
runs with replacement within each task (stratified by task). Written here
with numpy/scipy because rliable 1.2.0 fails to import against pandas 3.
"""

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


def _percentile_interval(values, confidence):
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(values, [alpha, 1 - alpha])
  return float(lo), float(hi)


def mean_iqm(by_task, reps=2000, confidence=0.95, seed=0):
  """The mean over tasks of each task's IQM over runs, with a stratified
  bootstrap interval (runs resampled within each task).

  Args:
    by_task: one [runs] array per task (tasks may have other run counts).

  Returns:
    (mean IQM, lo, hi).
  """
  groups = [np.asarray(x, dtype=np.float64).ravel() for x in by_task]
  if not groups or any(not len(g) for g in groups):
    raise ValueError('Need at least one run on every task.')
  rng = np.random.default_rng(seed)
  boot = np.zeros(reps)
  for g in groups:
    boot += stats.trim_mean(g[rng.integers(0, len(g), (reps, len(g)))], 0.25,
                            axis=1)
  boot /= len(groups)
  point = float(np.mean([iqm(g) for g in groups]))
  return (point,) + _percentile_interval(boot, confidence)


def _prob_greater(x, y):
  """P(X > Y) + P(X = Y) / 2 over all pairs of rows' runs: [B, n], [B, m]
  -> [B] (the Mann-Whitney U statistic over n * m)."""
  greater = (x[:, :, None] > y[:, None, :]).mean((1, 2))
  ties = (x[:, :, None] == y[:, None, :]).mean((1, 2))
  return greater + 0.5 * ties


def probability_of_improvement(x_by_task, y_by_task, reps=2000,
                               confidence=0.95, seed=0):
  """rliable's probability of improvement of X over Y, with an interval.

  P(X > Y) = mean over tasks of P(X_t > Y_t), where P(X_t > Y_t) is the
  chance that a run of X scores above a run of Y on task t (ties count
  half). The interval is a stratified bootstrap: both methods' runs are
  resampled within each task, independently.

  Args:
    x_by_task, y_by_task: one [runs] array per task, the same tasks.

  Returns:
    (probability, lo, hi).
  """
  if len(x_by_task) != len(y_by_task) or not len(x_by_task):
    raise ValueError(f'Need the same tasks for both, got {len(x_by_task)} '
                     f'and {len(y_by_task)}.')
  rng = np.random.default_rng(seed)
  point, boot = 0.0, np.zeros(reps)
  for x, y in zip(x_by_task, y_by_task, strict=True):
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    point += float(_prob_greater(x[None], y[None])[0])
    boot += _prob_greater(x[rng.integers(0, len(x), (reps, len(x)))],
                          y[rng.integers(0, len(y), (reps, len(y)))])
  n = len(x_by_task)
  return (point / n,) + _percentile_interval(boot / n, confidence)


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

"""rliable's probability of improvement and performance profiles, with
their stratified-bootstrap intervals (the board's matrices and bands).

Written here with numpy for the reason `launch.scoring.stats` gives: rliable
1.2.0 fails to import against pandas 3.
"""

import collections
import functools

import numpy as np

from launch.scoring.stats import REPS
from launch.scoring.stats import percentile_interval
from launch.scoring.stats import task_arrays


# Resamples per block of the matrix's outer products at 20 runs a side
# (fewer for more runs): about 16 MB of float32 at a time.
_CHUNK = 10_000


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
  xs, ys = task_arrays(x_by_task), task_arrays(y_by_task)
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
  return (point / n,) + percentile_interval(boot / n, confidence)


def improvement_matrix(by_method, order, reps=REPS, confidence=0.95, seed=0):
  """{x: {y: [P(x > y), lo, hi]}} for every pair of `order`, x != y: the
  board's matrix, equal bit for bit to `probability_of_improvement` pair by
  pair, with P(y > x) = 1 - P(x > y) in every resample (the mirror image).

  The pairs that draw the same resample counts (the same run counts on
  every task, `_improvement_counts`) are computed together, task by task:
  one matrix product of the resamples' count outer products by all the
  pairs' wins matrices, instead of one product per pair. The sums are
  exact in float32 (see `probability_of_improvement`), so the grouping
  changes no bit.

  Args:
    by_method: {method: one [runs] array per task}, the same tasks.
    order: the methods, in the matrix's order.
  """
  arrays = {m: task_arrays(by_method[m]) for m in order}
  groups = collections.defaultdict(list)
  for i, x in enumerate(order):
    for y in order[i + 1:]:
      if len(arrays[x]) != len(arrays[y]):
        raise ValueError(f'{x} and {y} are not on the same tasks.')
      groups[tuple((len(a), len(b)) for a, b in zip(
          arrays[x], arrays[y], strict=True))].append((x, y))
  out = {x: {} for x in order}
  for sizes, pairs in groups.items():
    counts = _improvement_counts(seed, reps, sizes)
    point = np.zeros(len(pairs))
    boot = np.zeros((len(pairs), reps))
    for t, (w, v) in enumerate(counts):
      n, m = sizes[t]
      # Every pair's wins matrix K [n, m], flattened: [pairs, n m].
      wins_flat = np.empty((len(pairs), n * m), dtype=np.float32)
      for k, (x, y) in enumerate(pairs):
        xt, yt = arrays[x][t][:, None], arrays[y][t][None]
        wins = (xt > yt) + 0.5 * (xt == yt)
        point[k] += wins.mean()
        wins_flat[k] = wins.ravel()
      # w^T K v = <w v^T, K>: the outer products of the resample counts
      # [reps, n m] are the same for every pair, so one matrix product
      # gives all pairs. Each term and partial sum is a multiple of 0.5 of
      # at most n m (400 for 20 runs), exact in float32 in any order: the
      # numbers of `probability_of_improvement`, bit for bit.
      step = max(1, _CHUNK * 400 // (n * m))
      for start in range(0, reps, step):
        stop = min(reps, start + step)
        outer = (w[start:stop, :, None] * v[start:stop, None, :]).reshape(
            stop - start, n * m)
        boot[:, start:stop] += (outer @ wins_flat.T).T.astype(np.float64) / (
            n * m)
    tasks = len(sizes)
    for k, (x, y) in enumerate(pairs):
      p = point[k] / tasks
      lo, hi = percentile_interval(boot[k] / tasks, confidence)
      out[x][y] = [float(p), lo, hi]
      out[y][x] = [1 - float(p), 1 - hi, 1 - lo]
  return out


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
  boot = np.zeros((reps, len(taus)))
  groups = task_arrays(by_task)
  counts = _profile_counts(seed, reps, tuple(len(g) for g in groups))
  for g, c in zip(groups, counts, strict=True):
    # Above each tau, per run, then the resampled runs' mean: [reps, K].
    above = (g[:, None] > taus[None]).astype(np.float64)
    boot += c @ above / len(g)
  boot /= len(groups)
  alpha = (1 - confidence) / 2
  lo, hi = np.quantile(boot, [alpha, 1 - alpha], axis=0)
  return lo, hi


@functools.lru_cache(maxsize=8)
def _profile_counts(seed, reps, sizes):
  """Per task of `sizes` (its run counts), the resample counts [reps, runs]
  `performance_profile_band` draws from `seed`, task by task: the same for
  every row with those run counts (as `_improvement_counts`), so drawn
  once. Read-only."""
  rng = np.random.default_rng(seed)
  # As float64, so that the product with the runs' 0/1 above-tau matrix is
  # BLAS's (integer sums of at most n ones: exact in any order).
  out = tuple(_resample_counts(rng, n, reps).astype(np.float64)
              for n in sizes)
  for c in out:
    c.flags.writeable = False
  return out

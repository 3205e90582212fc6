"""IQM and bootstrap intervals against hand-worked numbers."""

import numpy as np
import pytest

from launch.scoring import improvement
from launch.scoring import stats


def test_iqm_hand_worked():
  # Sorted: -50 0 | 1 3 4 5 | 6 100; the middle four average 3.25.
  assert stats.iqm([0, 1, 3, 4, 5, 6, 100, -50]) == pytest.approx(3.25)
  assert stats.iqm([2.0]) == 2.0


def test_bootstrap_interval_covers_and_is_deterministic():
  scores = np.linspace(0, 1, 20)
  lo, hi = stats.stratified_bootstrap_ci(scores)
  assert lo < stats.iqm(scores) < hi
  assert (lo, hi) == stats.stratified_bootstrap_ci(scores)


def test_bootstrap_interval_hand_worked():
  # Two runs of two tasks: task 0's [0, 1], task 1's [0.5, 0.5]. The IQM
  # of 4 scores is the mean of the middle two. Task 0's resample is {0, 0},
  # {0, 1} or {1, 1} (1/4, 1/2, 1/4); beside task 1's two 0.5s the IQMs are
  # 0.25, 0.5 and 0.75, so the 95% interval is exactly (0.25, 0.75). A
  # resample of the 4 pooled scores would draw three 0s (IQM 0) 5% of the
  # time, a low end of 0; one that kept the sample as it is, (0.5, 0.5).
  scores = np.array([[0.0, 0.5], [1.0, 0.5]])
  assert stats.stratified_bootstrap_ci(scores) == pytest.approx((0.25, 0.75))


def test_stratified_resampling_stays_within_tasks():
  # Task 0 scores all 0, task 1 all 1: any within-task resample has IQM 0.5.
  scores = np.stack([np.zeros(6), np.ones(6)], axis=1)
  assert stats.stratified_bootstrap_ci(scores) == (0.5, 0.5)
  # The board's own statistic (`aggregate_iqm`, runs as lists per task),
  # with other run counts: 3 zeros and 9 ones pool to 12 scores whose middle
  # six (sorted[3:9]) are ones in every within-task resample. A pooled
  # resample of the 12 draws 4 or more zeros most of the time (IQM < 1).
  assert stats.aggregate_iqm([np.zeros(6), np.ones(6)]) == (0.5, 0.5, 0.5)
  assert stats.aggregate_iqm([np.zeros(3), np.ones(9)]) == (1.0, 1.0, 1.0)



def test_aggregate_iqm_with_a_constant_task_takes_its_width_from_the_other():
  # Task 0: 4 runs at v, below every run of task 1 (8 in [0.5, 1]). Pooled,
  # the IQM of 12 is the mean of sorted[3:9]: task 0's 4th run (v) and task
  # 1's 5 lowest, in every within-task resample (task 0 resamples to four
  # v's). So v = 0.3 rather than 0 adds 0.3 / 6 = 0.05 to every resample
  # and to the point: the same interval, moved. A pooled resample holds
  # from 0 to 12 of task 0's runs, and its shift differs from resample to
  # resample (0.05 only where it drew exactly 4).
  varying = np.linspace(0.5, 1.0, 8)
  point, lo, hi = stats.aggregate_iqm([np.zeros(4), varying], reps=2000)
  assert hi - lo > 0.05  # The varying task's width, which is not nothing.
  assert stats.aggregate_iqm([np.full(4, 0.3), varying], reps=2000) == (
      pytest.approx((point + 0.05, lo + 0.05, hi + 0.05)))


def test_aggregate_iqm_resamples_within_each_task_as_brute_force():
  # Other run counts (1, 3, 25) and values: each resample is each task's
  # own runs drawn with replacement, as many as it has, pooled; the
  # interval is the percentile interval of those pools' IQMs.
  rng = np.random.default_rng(7)
  by_task = [[0.9], rng.uniform(0, 0.3, 3).tolist(),
             rng.uniform(0.4, 1.0, 25).tolist()]
  reps = 300
  point, lo, hi = stats.aggregate_iqm(by_task, reps=reps, seed=5)
  draws = np.random.default_rng(5)  # The same generator, task by task.
  idx = [draws.integers(0, len(t), (reps, len(t))) for t in by_task]
  iqms = [stats.iqm(np.concatenate([np.asarray(t)[i[k]] for t, i in
                                    zip(by_task, idx, strict=True)]))
          for k in range(reps)]
  assert point == stats.iqm(np.concatenate(by_task))
  assert (lo, hi) == pytest.approx(tuple(np.percentile(iqms, [2.5, 97.5])),
                                   rel=1e-12)


def test_probability_of_improvement_hand_worked():
  # Task 1: x always above y: 1. Task 2: x = [1, 0], y = [1, 1]: pairs
  # (1,1) tie 0.5, (1,1) 0.5, (0,1) 0, (0,1) 0 -> 0.25. Mean 0.625.
  p, lo, hi = improvement.probability_of_improvement([[2, 3], [1, 0]],
                                               [[0, 1], [1, 1]])
  assert p == pytest.approx(0.625) and lo <= p <= hi
  assert improvement.probability_of_improvement([[1.0] * 3], [[1.0] * 3]) == (
      0.5, 0.5, 0.5)


def test_performance_profile_hand_worked():
  profile = improvement.performance_profile([[0.1, 0.5, 0.9, 1.0], [0.0, 1.0]],
                                      [0.0, 0.5, 0.95])
  # Task 1: 4/4, 2/4, 1/4 above; task 2: 1/2, 1/2, 1/2.
  np.testing.assert_allclose(profile, [0.75, 0.5, 0.375])


def test_check_paired_seeds_names_the_task_whose_seeds_differ():
  stats.check_paired_seeds([[0, 1, 2], [3, 4]], [[0, 1, 2], [3, 4]])
  with pytest.raises(ValueError, match=r'on reacher3/g_prime the seeds are '
                     r'\[3, 4\] and \[4, 3\]'):
    stats.check_paired_seeds([[0, 1, 2], [3, 4]], [[0, 1, 2], [4, 3]],
                             tasks=['reacher3/g', 'reacher3/g_prime'])
  # Without names, a task is named by its position.
  with pytest.raises(ValueError, match=r'on 0 the seeds are \[0\] and \[1\]'):
    stats.check_paired_seeds([[0]], [[1]])
  # Other numbers of tasks are an error too, not a silent zip.
  with pytest.raises(ValueError):
    stats.check_paired_seeds([[0], [1]], [[0]])


def test_stratified_mean_diff_checks_the_seeds_it_pairs():
  a, b = [[0.2, 0.5, 0.9], [1.0, 0.0]], [[0.1, 0.4, 0.8], [0.5, 0.5]]
  seeds = [[0, 1, 2], [0, 1]]
  plain = stats.stratified_mean_diff(a, b, paired=True)
  # Matching seeds: the same numbers as without them.
  assert stats.stratified_mean_diff(a, b, paired=True,
                                    seeds=(seeds, seeds)) == plain
  with pytest.raises(ValueError, match=r'on 1 the seeds are \[0, 1\] and '
                     r'\[1, 0\]'):
    stats.stratified_mean_diff(a, b, paired=True,
                               seeds=(seeds, [[0, 1, 2], [1, 0]]))
  # Unpaired resamples do not pair runs, so their seeds are not checked.
  assert stats.stratified_mean_diff(a, b, seeds=(seeds, [[5, 6, 7], [8, 9]])
                                    ) == stats.stratified_mean_diff(a, b)


def test_the_vectorised_iqm_bootstrap_is_bit_for_bit_the_per_resample_one():
  # The reports' intervals are compared key by key by launch.reproduce:
  # the one-call path must give the very numbers of one trim_mean each.
  rng = np.random.default_rng(3)
  one_each = lambda r: stats.iqm(r)  # noqa: E731  (not `iqm` itself)
  for k in range(12):
    shape = (int(rng.integers(1, 30)), int(rng.integers(1, 4)))
    x = (rng.uniform(size=shape) if k % 2 else
         rng.choice(np.linspace(0, 1, 21), size=shape))  # Ties, as rates.
    assert stats.stratified_bootstrap_ci(x) == stats.stratified_bootstrap_ci(
        x, statistic=one_each)


def test_the_boards_matrix_equals_probability_of_improvement_pair_by_pair():
  # The batched matrix (pairs with the same run counts drawn together) is
  # the pairwise statistic bit for bit, ties and unequal run counts too,
  # and P(y > x) mirrors P(x > y).
  rng = np.random.default_rng(3)
  methods = ['a', 'b', 'c', 'short']
  data = {m: [np.round(rng.random(7 if m == 'short' else 12), 1)
              for _ in range(3)] for m in methods}
  matrix = improvement.improvement_matrix(data, methods, reps=500)
  for i, x in enumerate(methods):
    for y in methods[i + 1:]:
      p, lo, hi = improvement.probability_of_improvement(data[x], data[y],
                                                         reps=500)
      assert matrix[x][y] == [p, lo, hi]
      assert matrix[y][x] == [1 - p, 1 - hi, 1 - lo]
  with pytest.raises(ValueError, match='not on the same tasks'):
    improvement.improvement_matrix({'a': data['a'], 'b': data['b'][:2]},
                                   ['a', 'b'])



def test_trim_mean_is_scipys_bit_for_bit():
  # The judging commands use this numpy copy of scipy's steps, to spare
  # scipy.stats' import: the same numbers, ties and odd sizes included.
  scipy_stats = pytest.importorskip('scipy.stats')
  rng = np.random.default_rng(11)
  for k in range(20):
    shape = (int(rng.integers(1, 40)), int(rng.integers(1, 5)))
    x = (rng.uniform(size=shape) if k % 2 else
         rng.choice(np.linspace(0, 1, 21), size=shape))
    for axis in (0, 1):
      assert np.array_equal(stats.trim_mean(x, 0.25, axis),
                            scipy_stats.trim_mean(x, 0.25, axis=axis))
    assert stats.iqm(x) == float(scipy_stats.trim_mean(x.ravel(), 0.25))
  with pytest.raises(ValueError, match='Proportion too big'):
    stats.trim_mean(np.ones(4), 0.75)


def test_a_paired_difference_resamples_as_brute_force_after_other_rows():
  # The board shares each row's resampled IQMs between its interval and
  # its differences (`bootstrap_iqms`, cached): a paired difference must
  # still be the paired bootstrap, resample by resample, whatever was
  # computed before it.
  rng = np.random.default_rng(5)
  a, b, c = ([rng.uniform(size=n) for n in (6, 9)] for _ in range(3))
  stats.aggregate_iqm(a, reps=300)
  stats.aggregate_iqm_difference(c, a, reps=300)
  diff, lo, hi = stats.aggregate_iqm_difference(a, b, reps=300)
  draws = np.random.default_rng(0)
  idx = [draws.integers(0, len(t), (300, len(t))) for t in a]
  def pooled(row, k):
    return np.concatenate([t[i[k]] for t, i in zip(row, idx, strict=True)])
  boot = [stats.iqm(pooled(a, k)) - stats.iqm(pooled(b, k))
          for k in range(300)]
  assert diff == stats.iqm(np.concatenate(a)) - stats.iqm(np.concatenate(b))
  assert (lo, hi) == pytest.approx(tuple(np.percentile(boot, [2.5, 97.5])),
                                   rel=1e-12)


def test_the_profile_band_resamples_as_brute_force():
  # Its resample counts are drawn once per run counts and shared by rows.
  rng = np.random.default_rng(2)
  taus = np.linspace(0, 1, 5)
  rows = [[rng.uniform(size=n) for n in (4, 7)] for _ in range(2)]
  for row in rows:
    lo, hi = improvement.performance_profile_band(row, taus, reps=400)
    draws = np.random.default_rng(0)
    idx = [draws.integers(0, len(t), (400, len(t))) for t in row]
    boot = np.mean([(t[i][:, :, None] > taus).mean(1)
                    for t, i in zip(row, idx, strict=True)], axis=0)
    assert lo == pytest.approx(np.quantile(boot, 0.025, axis=0), rel=1e-12)
    assert hi == pytest.approx(np.quantile(boot, 0.975, axis=0), rel=1e-12)


def test_the_rank_sort_of_the_resamples_is_the_score_sort_bit_for_bit():
  """`bootstrap_iqms` sorts int16 ranks of the pooled scores instead of
  the scores: the same IQMs, bit for bit, as gathering the scores and
  sorting them (`_iqm_rows`), ties and other run counts included."""
  rng = np.random.default_rng(3)
  for trial in range(40):
    sizes = tuple(int(n) for n in rng.integers(1, 25, rng.integers(1, 9)))
    # Rounded scores: many ties, within and across tasks.
    groups = [np.round(rng.random(n), int(rng.integers(1, 4))) for n in sizes]
    got = stats.bootstrap_iqms(groups, reps=300, seed=trial)
    # The resamples as `aggregate_iqm` draws them: each task's runs, with
    # replacement, task by task from one generator.
    draws = np.random.default_rng(trial)
    expected = stats._iqm_rows(np.concatenate(  # pylint: disable=protected-access
        [g[draws.integers(0, len(g), (300, len(g)))] for g in groups], axis=1))
    assert np.array_equal(got, expected), trial

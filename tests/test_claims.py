"""The claim verdicts: hand-made reports with known answers."""

import numpy as np
import pytest

from launch import claims
from launch import effects
from launch import stats


def _results(success_of, selection=None):
  """Reports of every paper method on the eight targets; success_of(method,
  target) gives each run's success in every phase, 5 runs."""
  results = []
  for targets in claims.TABLES.values():
    for target in targets:
      for method in ('ppo', 'apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75',
                     'apgt_a1', 'ptf'):
        runs = np.asarray(success_of(method, target), dtype=float)
        results.append({
            'target': target, 'method': method, 'episodes': 1000,
            'phases': {'success_per_run': np.repeat(
                runs[:, None], 5, axis=1).tolist()},
            'selection': (selection or {}).get((target, method))})
  return results


def test_stratified_mean_diff_hand_worked():
  # Task means a: (1 + 0) / 2 = 0.5; b: 0.
  assert stats.stratified_mean_diff([[1, 1], [0, 0]], [[0, 0], [0, 0]]) == (
      0.5, 0.5, 0.5)
  diff, lo, hi = stats.stratified_mean_diff([[1, 0]] * 4, [[0.5, 0.5]] * 4)
  assert diff == 0.0 and lo < 0 < hi


def test_claims_follow_the_intervals():
  def success(method, target):
    if method in ('apgt_a0.25', 'apgt_a0.5'):
      return [1.0] * 5                           # Beat PPO (0.5) clearly.
    if method == 'apgt_a0.75':
      return [1.0, 0.0, 1.0, 0.0, 0.5]           # Mean 0.5: no difference.
    if method == 'apgt_a1':
      return [0.0] * 5                           # Worse: as the paper says.
    if method == 'ptf':
      return [0.9] * 5                           # Better: the opposite.
    return [0.5] * 5
  rows = claims.judge(_results(success))
  verdicts = {(r['table'], r['phase'], r['method']): r['verdict']
              for r in rows}
  assert verdicts[('III', '40%', 'apgt_a0.5')] == 'reproduced'
  assert verdicts[('IV', 'end', 'apgt_a0.75')] == (
      'not reproduced: no difference')
  assert verdicts[('III', 'end', 'apgt_a1')] == 'reproduced'
  assert verdicts[('IV', 'end', 'ptf')] == 'not reproduced: the opposite'
  groups = claims.group_verdicts(rows)
  assert groups[('alpha 0.25, 0.5 and 0.75 beat PPO', 'III')] == 'partly'
  assert groups[('PTF is worse than PPO', 'IV')] == 'not reproduced'
  assert len(rows) == 2 * (3 * 2 + 1 + 1)


def test_selection_share_of_the_right_sources():
  shares = {'reacher2/G1': [0.0, 0.0, 0.3, 0.0, 0.0],
            'reacher2/G4': [1.0, 1.0, 0.4, 1.0, 1.0]}
  selection = {('reacher3/g', 'apgt_a0.5'): shares,
               ('reacher3/g_prime', 'apgt_a0.5'): shares}
  rows = {r['target']: r for r in claims.selection(
      _results(lambda m, t: [0.5] * 5, selection))}
  # Episode 500 of 1000 is in phase 2; g: G1 alone (0.3); g': G1 + G4.
  assert rows['reacher3/g']['share'] == pytest.approx(0.3)
  assert rows['reacher3/g']['verdict'] == 'not reproduced'
  assert rows['reacher3/g_prime']['share'] == pytest.approx(0.7)
  assert rows['reacher3/g_prime']['verdict'] == 'reproduced'


def test_missing_experiment_is_named():
  results = [r for r in _results(lambda m, t: [0.5] * 5)
             if not r['target'].startswith('insert4')]
  with pytest.raises(ValueError, match='No ppo runs for insert4/g'):
    claims.judge(results)


def test_paired_bootstrap_resamples_the_differences_of_paired_runs():
  # Paired runs differ by exactly 0.1 each: every paired resample gives
  # 0.1; unpaired resamples spread around it.
  a, b = [[0.2, 0.5, 0.9, 0.3]], [[0.1, 0.4, 0.8, 0.2]]
  assert stats.stratified_mean_diff(a, b, paired=True) == pytest.approx(
      (0.1, 0.1, 0.1))
  _, lo, hi = stats.stratified_mean_diff(a, b)
  assert lo < 0 < 0.1 < hi
  with pytest.raises(ValueError, match='same runs of both methods'):
    stats.stratified_mean_diff([[1.0, 0.0]], [[1.0]], paired=True)


@pytest.mark.parametrize('paper, lo, hi, verdict', [
    (0.10, 0.05, 0.15, "at the paper's size"),
    (0.10, 0.02, 0.06, 'same direction, smaller'),
    (0.10, 0.12, 0.20, 'same direction, larger'),
    (-0.30, -0.20, -0.10, 'same direction, smaller'),
    (0.10, -0.02, 0.05, 'no difference'),
    (0.10, -0.09, -0.01, 'opposite'),
    (-0.02, -0.01, 0.03, 'no difference, as the paper'),
    (0.00, 0.01, 0.04, 'a difference the paper does not show'),
])
def test_effect_size_verdicts(paper, lo, hi, verdict):
  assert effects.verdict(paper, lo, hi) == verdict


def test_cells_beside_the_paper_and_claims_the_table_does_not_make():
  # Every method 0.1 above PPO on every target, run by run.
  def success(method, target):
    return [0.6] * 5 if method == 'ppo' else [0.7] * 5
  rows = effects.cells(_results(success))
  assert len(rows) == 2 * 5 * 5
  by = {(r['table'], r['method'], r['phase']): r for r in rows}
  # Table IV, alpha 0.25 at 60%: the paper has 0.66 - 0.64 = +0.02, no
  # difference; ours is +0.1 on every resample.
  assert by[('IV', 'apgt_a0.25', 60)]['paper'] == pytest.approx(0.02)
  assert by[('IV', 'apgt_a0.25', 60)]['verdict'] == (
      'a difference the paper does not show')
  # Table III, alpha 0.5 at 60%: +0.15 in the paper, +0.1 here.
  assert by[('III', 'apgt_a0.5', 60)]['verdict'] == 'same direction, smaller'
  assert by[('IV', 'ptf', 100)]['verdict'] == 'opposite'
  at, shown, total = effects.summary(rows)['III']
  assert total == 25 and shown == 18 and at == 0
  # Table III's end: the paper shows no gain of the alphas, so the claim
  # that they beat PPO is not counted there.
  claimed = {(r['table'], r['phase'], r['method']): r['verdict']
             for r in claims.judge(_results(success))}
  assert claimed[('III', 'end', 'apgt_a0.5')] == claims.NOT_CLAIMED
  assert claimed[('IV', 'end', 'apgt_a0.5')] == 'reproduced'


def test_claims_about_methods_not_run_are_left_out():
  results = [r for r in _results(lambda m, t: [0.5] * 5)
             if r['method'] in ('ppo', 'ptf')]
  rows = claims.judge(results)
  assert {r['method'] for r in rows} == {'ptf'}
  assert {r['method'] for r in effects.cells(results)} == {'ptf'}

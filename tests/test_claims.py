"""The claim verdicts: hand-made reports with known answers."""

import numpy as np
import pytest

from launch import claims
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

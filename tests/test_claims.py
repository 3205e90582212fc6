"""The claim verdicts: hand-made reports with known answers."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from launch.scoring import claims
from launch.scoring import effects
from launch.scoring import inputs as inputs_lib
from launch.scoring import stats

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _results(success_of, selection=None):
  """Reports of every paper method on the eight targets; success_of(method,
  target) gives each run's success in every phase, seeds 0, 1, ... as
  `launch.run` records them."""
  results = []
  for targets in claims.TABLES.values():
    for target in targets:
      for method in ('ppo', 'apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75',
                     'apgt_a1', 'ptf'):
        runs = np.asarray(success_of(method, target), dtype=float)
        results.append({
            'target': target, 'method': method, 'episodes': 1000,
            'num_seeds': len(runs), 'job_seeds': [list(range(len(runs)))],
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
      # Mean 0.5, within about 0.04 of PPO: no difference, and not the
      # paper's +0.07 to +0.38 (a wider spread would be inconclusive).
      return [0.6, 0.4, 0.6, 0.4, 0.5]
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


def test_a_table_missing_an_experiment_is_left_out_and_named():
  results = [r for r in _results(lambda m, t: [0.5] * 5)
             if not r['target'].startswith('insert4')]
  rows = claims.judge(results)
  assert {r['table'] for r in rows} == {'III'}
  assert {r['table'] for r in effects.cells(results)} == {'III'}
  present, missing = claims.tables_present(results)
  assert list(present) == ['III']
  assert missing == {'IV': ['insert4/g', 'insert4/g_prime']}


def test_no_table_whole_is_an_error_naming_what_each_lacks():
  results = [r for r in _results(lambda m, t: [0.5] * 5)
             if not r['target'].startswith(('reacher4', 'insert3'))]
  with pytest.raises(ValueError, match=(
      'Table III lacks reacher4/g, reacher4/g_prime; Table IV lacks '
      'insert3/g, insert3/g_prime.*reacher3 and reacher4 \\(Table III\\) '
      'or insert3 and insert4 \\(Table IV\\)')):
    claims.judge(results)


def test_a_method_on_only_some_targets_of_a_table_is_named():
  results = [r for r in _results(lambda m, t: [0.5] * 5)
             if not (r['method'] == 'ptf' and r['target'] == 'reacher4/g')]
  with pytest.raises(ValueError, match='No ptf runs for reacher4/g'):
    claims.judge(results)


def test_one_table_of_the_shipped_references():
  inputs = ['ref:paper_protocol/reacher3', 'ref:paper_protocol/reacher4']
  text, data = claims.claims_of(inputs)
  assert {r['table'] for r in data['claims']} == {'III'}
  assert {c['table'] for c in data['cells']} == {'III'}
  assert 'Table IV is not judged: no PPO runs for insert3/g' in text
  assert '### Table III, cell by cell' in text
  assert '### Table IV' not in text
  # The same Table III as judged beside Table IV: the shipped claims.
  with open(os.path.join(ROOT, 'baselines', 'claims',
                         'claims_paper.json')) as f:
    shipped = json.load(f)
  assert data['claims'] == [r for r in shipped['claims']
                            if r['table'] == 'III']
  assert data['cells'] == [c for c in shipped['cells'] if c['table'] == 'III']


def _cli(*args, cwd):
  return subprocess.run([sys.executable, '-m', 'launch.claims', *args],
                        cwd=cwd, capture_output=True, text=True,
                        env=dict(os.environ, PYTHONPATH=ROOT), check=False)


def test_cli_judges_one_table_and_refuses_unpaired_seeds(tmp_path):
  done = _cli('ref:reacher3', 'ref:reacher4', f'--out={tmp_path}',
              cwd=tmp_path)
  assert done.returncode == 0, done.stderr
  assert (tmp_path / 'claims.md').read_text().startswith(
      'Protocol: paper; bootstrap: paired.')
  # reacher3's PPO as if it had run seeds 20-39: no pair for the others.
  path = inputs_lib.reference_path('reacher3', 'paper')
  with open(path) as f:
    report = json.load(f)
  for r in report['results']:
    if r['method'] == 'ppo' and r['target'] == 'reacher3/g':
      r['job_seeds'] = [list(range(20, 40))]
  with open(tmp_path / 'reacher3.json', 'w') as f:
    json.dump(report, f)
  done = _cli(str(tmp_path / 'reacher3.json'), 'ref:reacher4',
              f'--out={tmp_path}', cwd=tmp_path)
  assert done.returncode != 0
  assert 'Traceback' not in done.stderr
  line, = done.stderr.strip().splitlines()
  assert line.startswith('error: apgt_a0.25 against ppo: A paired bootstrap '
                         'needs run k of both methods under one seed; on '
                         'reacher3/g the seeds are [0, 1, 2')
  # Unpaired, the seeds need not match.
  assert _cli(str(tmp_path / 'reacher3.json'), 'ref:reacher4',
              '--bootstrap=unpaired', f'--out={tmp_path}',
              cwd=tmp_path).returncode == 0


def test_runs_whose_seeds_differ_are_refused():
  results = _results(lambda m, t: [0.5] * 5)
  for r in results:
    if r['method'] == 'apgt_a0.5' and r['target'] == 'insert3/g_prime':
      r['job_seeds'] = [[3, 4], [0, 1, 2]]  # In order: 0-4 all the same.
    if r['method'] == 'ptf' and r['target'] == 'reacher4/g':
      r['job_seeds'] = [[5, 6, 7, 8, 9]]
  message = ('ptf against ppo: A paired bootstrap needs run k of both '
             'methods under one seed; on reacher4/g the seeds are '
             r'\[5, 6, 7, 8, 9\] and \[0, 1, 2, 3, 4\]')
  with pytest.raises(ValueError, match=message):
    effects.cells(results)
  with pytest.raises(ValueError, match=message):
    claims.judge(results)
  assert claims.judge(results, paired=False)
  # Without ptf, apgt_a0.5's jobs merge to seeds 0-4: paired as before.
  kept = [r for r in results if r['method'] != 'ptf']
  assert claims.judge(kept) == claims.judge(
      [r for r in _results(lambda m, t: [0.5] * 5) if r['method'] != 'ptf'])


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
    # Excludes 0 and holds the paper's +0.10: at its size.
    (0.10, 0.05, 0.15, "at the paper's size"),
    (-0.30, -0.40, -0.25, "at the paper's size"),
    # Excludes both, on the paper's side: below or above its size.
    (0.10, 0.02, 0.06, 'same direction, smaller'),
    (0.10, 0.12, 0.20, 'same direction, larger'),
    (-0.30, -0.20, -0.10, 'same direction, smaller'),
    (-0.30, -0.50, -0.35, 'same direction, larger'),
    # Holds 0 and the paper's value: a wide interval says neither.
    (0.10, -0.02, 0.15, 'inconclusive'),
    (-0.30, -0.40, 0.05, 'inconclusive'),
    (0.10, 0.00, 0.10, 'inconclusive'),          # Both on its bounds.
    # Holds 0 but not the paper's value.
    (0.10, -0.02, 0.05, 'no difference'),
    (-0.30, -0.20, 0.00, 'no difference'),        # 0 on its bound.
    # Excludes 0 on the other side.
    (0.10, -0.09, -0.01, 'opposite'),
    (-0.30, 0.01, 0.10, 'opposite'),
    # The paper shows no difference (within 0.02).
    (-0.02, -0.01, 0.03, 'no difference, as the paper'),
    (0.00, 0.01, 0.04, 'a difference the paper does not show'),
])
def test_effect_size_verdicts(paper, lo, hi, verdict):
  assert effects.verdict(paper, lo, hi) == verdict


@pytest.mark.parametrize('sign, paper, lo, hi, verdict', [
    (+1, 0.12, 0.08, 0.13, 'reproduced'),
    (-1, -0.49, -0.06, -0.01, 'reproduced'),
    (+1, 0.36, -0.07, -0.02, 'not reproduced: the opposite'),
    (-1, -0.67, 0.01, 0.04, 'not reproduced: the opposite'),
    # Holds 0 but not the paper's difference: it is ruled out.
    (+1, 0.36, -0.01, 0.04, 'not reproduced: no difference'),
    (-1, -0.75, -0.02, 0.01, 'not reproduced: no difference'),
    # Holds both: neither reproduced nor ruled out.
    (+1, 0.07, -0.01, 0.09, claims.INCONCLUSIVE),
    (-1, -0.24, -0.30, 0.02, claims.INCONCLUSIVE),
    # The paper's table shows no difference in the claimed direction.
    (+1, 0.02, 0.10, 0.20, claims.NOT_CLAIMED),
    (-1, 0.05, -0.20, -0.10, claims.NOT_CLAIMED),
])
def test_claim_verdicts(sign, paper, lo, hi, verdict):
  assert claims.claim_verdict(sign, paper, lo, hi) == verdict


def test_group_verdicts_with_inconclusive_cells():
  def rows(*verdicts):
    return [{'claim': 'c', 'table': 'III', 'verdict': v} for v in verdicts]
  def group(*verdicts):
    return claims.group_verdicts(rows(*verdicts))[('c', 'III')]
  assert group(claims.INCONCLUSIVE, claims.INCONCLUSIVE) == 'inconclusive'
  assert group('reproduced', claims.INCONCLUSIVE) == 'partly'
  assert group('not reproduced: no difference', claims.INCONCLUSIVE) == (
      'not reproduced')
  assert group(claims.NOT_CLAIMED, claims.INCONCLUSIVE) == 'inconclusive'
  assert group(claims.NOT_CLAIMED) == 'not claimed'


def test_wide_intervals_are_inconclusive_not_at_the_paper_size():
  # PPO 0.5 on every run; apgt_a0.25 0 or 1: its task means 0.6, so +0.1
  # over PPO with a paired interval far wider than the paper's +0.12 at
  # 40% on Table III, and than 0.
  def success(method, target):
    return [1.0, 0.0, 1.0, 0.0, 1.0] if method == 'apgt_a0.25' else [0.5] * 5
  by = {(r['table'], r['method'], r['phase']): r
        for r in effects.cells(_results(success))}
  cell = by[('III', 'apgt_a0.25', 40)]
  lo, hi = cell['ci95']
  assert cell['paper'] == pytest.approx(0.12)
  assert lo < 0 < 0.12 < hi and cell['ours'] == pytest.approx(0.1)
  assert cell['verdict'] == 'inconclusive'
  at, unsure, shown, total = effects.summary(list(by.values()))['III']
  assert at == 0 and unsure >= 1 and (shown, total) == (18, 25)
  text = effects.markdown(list(by.values()))
  assert (f'0 of the 18 cells where the paper shows a difference from PPO '
          f'reproduce at its size; {unsure} inconclusive (our interval holds '
          "both 0 and the paper's value) (25 cells in all).") in text
  claimed = {(r['table'], r['phase'], r['method']): r['verdict']
             for r in claims.judge(_results(success))}
  assert claimed[('III', '40%', 'apgt_a0.25')] == claims.INCONCLUSIVE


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
  at, unsure, shown, total = effects.summary(rows)['III']
  assert total == 25 and shown == 18 and at == 0 and unsure == 0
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

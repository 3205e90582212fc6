"""The transfer metrics (`launch.scoring.metrics`) against hand-worked
numbers, the curves' order (`results.curve`), and the board ranked by each
metric: by area by default, by final success as it ranked before, time to
threshold lower-is-better, bad values refused in one line."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from configs import tiers
from launch.scoring import board as board_lib
from launch.scoring import board_rows
from launch.scoring import metrics
from launch.scoring import results as results_lib
from tests.test_launch import ROOT
from tests.test_leaderboard import LADDER

REPS = 2000


# -- per-run metrics -----------------------------------------------------------

def test_time_to_threshold_hand_worked():
  phases = [[0.0, 0.2, 0.6, 0.8, 0.9],   # Crosses 0.5 between 0.3 and 0.5.
            [0.8, 0.9, 0.9, 0.9, 0.9],   # There from its first phase.
            [0.1, 0.2, 0.3, 0.4, 0.45],  # Never: censored.
            [0.0, 0.5, 0.0, 0.0, 0.0],   # Exactly at a midpoint; then drops.
            [0.6, 0.2, 0.0, 0.0, 0.0]]   # First reaching counts, not staying.
  ttt, reached = metrics.time_to_threshold(phases, 0.5)
  # Row 0: 0.3 + (0.5 - 0.2) / (0.6 - 0.2) * 0.2 = 0.45.
  np.testing.assert_allclose(ttt, [0.45, 0.1, 1.0, 0.3, 0.1])
  assert reached.tolist() == [True, True, False, True, True]
  # The last phase only: 0.7 + (0.5 - 0.4) / (0.6 - 0.4) * 0.2 = 0.8.
  ttt, _ = metrics.time_to_threshold([[0.0, 0.1, 0.2, 0.4, 0.6]], 0.5)
  assert ttt[0] == pytest.approx(0.8)


def test_per_run_metrics_and_reached_share():
  phases = np.array([[0.1, 0.3, 0.5, 0.7, 0.9], [0.0, 0.0, 0.0, 0.0, 0.5]])
  got = metrics.per_run(phases, 0.6)
  np.testing.assert_allclose(got['area'], [0.5, 0.1])
  np.testing.assert_allclose(got['jumpstart'], [0.1, 0.0])
  np.testing.assert_allclose(got['final'], [0.9, 0.5])
  # 0.5 + (0.6 - 0.5) / 0.2 * 0.2 = 0.6; the second never: 1.0.
  np.testing.assert_allclose(got['time_to_threshold'], [0.6, 1.0])
  # 1 of 2 runs on one task and 2 of 2 on the other: 3 of 4 pooled.
  assert metrics.reached_share([phases, phases[:1].repeat(2, 0)], 0.6) == 0.75


def test_transfer_ratio_and_forward_transfer_hand_worked():
  row = [np.full(5, 0.6)] * 2
  ppo = [np.full(5, 0.3)] * 2
  got = metrics.ratios(row, ppo, paired=True, reps=REPS)
  # Constant runs: every resample is the point itself.
  assert got['transfer_ratio'] == pytest.approx([2.0, 2.0, 2.0])
  # (0.6 - 0.3) / (1 - 0.3) = 3 / 7.
  assert got['forward_transfer'] == pytest.approx([3 / 7] * 3)
  # PPO at 0: no ratio; forward transfer is the row's own area.
  got = metrics.ratios(row, [np.zeros(5)] * 2, paired=True, reps=REPS)
  assert got['transfer_ratio'] is None
  assert got['forward_transfer'] == pytest.approx([0.6] * 3)
  # PPO at 1: no forward transfer; the ratio is defined.
  got = metrics.ratios(row, [np.ones(5)] * 2, paired=True, reps=REPS)
  assert got['forward_transfer'] is None
  assert got['transfer_ratio'] == pytest.approx([0.6] * 3)


def test_a_ratio_unbounded_in_some_resamples_has_no_upper_end():
  # PPO's runs 0, 0, .5, .5, .5: IQM (0 + .5 + .5) / 3 = 1/3, but a
  # resample with 4 or 5 zeros (P = 5 * .4^4 * .6 + .4^5 = 8.7% > 2.5%) has
  # an IQM of 0: the ratio's upper end is unbounded, said as None.
  got = metrics.ratios([np.full(5, 0.5)], [np.array([0, 0, .5, .5, .5])],
                       paired=False, reps=REPS)
  point, lo, hi = got['transfer_ratio']
  assert point == pytest.approx(1.5) and lo == pytest.approx(1.0)
  assert hi is None
  json.dumps(got, allow_nan=False)  # No inf or NaN in the board's JSON.


@pytest.mark.parametrize('bad', ['foo', '', 'Area', None])
def test_unknown_rank_by_names_the_valid_values(bad):
  with pytest.raises(ValueError, match='area, jumpstart, final, '
                     'time_to_threshold'):
    metrics.check_rank_by(bad)


@pytest.mark.parametrize('bad', [0, 1, 1.5, -0.1, 'x', float('nan'), None])
def test_a_threshold_outside_0_1_is_refused(bad):
  with pytest.raises(ValueError, match='strictly between 0 and 1'):
    metrics.check_threshold(bad)
  assert metrics.check_threshold('0.25') == 0.25


def test_each_tier_threshold_leaves_ppo_sometimes_censored():
  """The chosen levels do what configs/tiers.py says of them: on the
  shipped scores, MLP PPO reaches the threshold in some runs and not in
  others, on both tiers."""
  boards = board_lib.build(board_rows.reference_inputs(), reps=200)
  for b in boards:
    assert b['threshold'] == tiers.THRESHOLDS[b['tier']]
    ppo = next(r for r in b['rows'] if r['method'] == 'ppo')
    assert 0.2 < ppo['reached'] < 0.8, (b['tier'], ppo['reached'])


# -- curves --------------------------------------------------------------------

def test_a_curve_does_not_depend_on_the_order_episodes_end():
  # Two envs. Env 0: a quick success (steps 0-2), another (3-5), then a
  # long failure (6-19); env 1: a long failure (0-9). The log holds them in
  # the order they end: 1, 1, 0, 0; by their start: 1, 0, 1, 0.
  success = np.array([[1, 1, 0, 0]])
  starts, envs = np.array([[0, 3, 0, 6]]), np.array([[0, 0, 1, 0]])
  assert results_lib.curve(success, points=2).tolist() == [[1.0, 0.0]]
  assert results_lib.curve(success, starts, envs, points=2).tolist() == [
      [0.5, 0.5]]
  # Any order of the same episodes gives the same curve.
  perm = [3, 1, 0, 2]
  assert results_lib.curve(success[:, perm], starts[:, perm], envs[:, perm],
                           points=2).tolist() == [[0.5, 0.5]]
  # Fewer episodes than points: one point an episode, none empty.
  assert results_lib.curve(success, starts, envs).shape == (1, 4)


def test_a_curve_ends_at_the_complete_cohort():
  # Lengths 3, 3, 10, 14: env 0's next episode begins at 20, env 1's at
  # 10, where the budget cut it off. Every episode here began before 10:
  # all kept.
  starts, envs = np.array([0, 3, 0, 6]), np.array([0, 0, 1, 0])
  lengths = np.array([3, 3, 10, 14])
  assert results_lib.complete(starts, envs, lengths).tolist() == [True] * 4
  # A quick success of env 0 beginning at 20, after env 1's cut at 10:
  # left out, and the curve ends on the cohort that began before 10.
  starts, envs = np.append(starts, 20), np.append(envs, 0)
  lengths = np.append(lengths, 2)
  keep = results_lib.complete(starts, envs, lengths)
  assert keep.tolist() == [True, True, True, True, False]
  success = np.array([[1, 1, 0, 0, 1]])
  got = results_lib.curve(success, starts[None], envs[None], lengths[None],
                          points=2)
  # Kept, by start: (0, env 0) 1, (0, env 1) 0, (3) 1, (6) 0.
  assert got.tolist() == [[0.5, 0.5]]
  # Without lengths, every episode: three parts of 5 -> [1/2, 1/2, 1].
  assert results_lib.curve(success, starts[None], envs[None],
                           points=3).tolist() == [[0.5, 0.5, 1.0]]


# -- the board by each metric -------------------------------------------------

def _entry(target, method, phases, episodes=600):
  runs = len(phases)
  return {'target': target, 'method': method, 'protocol': 'paper',
          'num_seeds': runs, 'episodes': episodes, 'time_limit': 2.0,
          'budget_unit': 'episodes', 'job_seeds': [list(range(runs))],
          'phases': {'success_per_run': phases},
          'final_success': {'per_run': [p[-1] for p in phases]}}


def _shifted(curve, runs=20, spread=0.02):
  return [list(np.clip(np.asarray(curve) + d, 0, 1))
          for d in np.linspace(-spread, spread, runs)]


# `fast` starts high and ends where `ppo` ends; `late` starts low and ends
# highest; `ppo` between. By area: fast, ppo, late; by final: late first.
# Run k of each is its curve shifted by the same d_k (no value clipped).
CURVES = {'fast': [0.5, 0.6, 0.6, 0.6, 0.6], 'ppo': [0.05, 0.3, 0.5, 0.6, 0.6],
          'late': [0.05, 0.05, 0.1, 0.4, 0.8]}


def _board(tmp_path, **kwargs):
  path = tmp_path / 'r.json'
  path.write_text(json.dumps({'experiment': 'ladder', 'results': [
      _entry(t, m, _shifted(c)) for t in LADDER for m, c in CURVES.items()]}))
  (board,) = board_lib.build([str(path)], reps=REPS, **kwargs)
  return board


def test_the_board_ranks_by_area_and_reranks_by_each_metric(tmp_path):
  b = _board(tmp_path)
  assert b['rank_by'] == 'area' and b['threshold'] == 0.3
  assert [r['method'] for r in b['rows']] == ['fast', 'ppo', 'late']
  fast = b['rows'][0]
  # Area: the mean of the five phases (the middle runs' IQM).
  assert fast['area'][0] == pytest.approx(np.mean(CURVES['fast']), abs=1e-9)
  assert fast['jumpstart'][0] == pytest.approx(0.5, abs=1e-9)
  # Transfer ratio 0.58 / 0.41 and forward transfer (0.58 - 0.41) / 0.59,
  # against PPO on the MLP; the intervals hold them.
  for name, value in (('transfer_ratio', 0.58 / 0.41),
                      ('forward_transfer', 0.17 / 0.59)):
    point, lo, hi = fast[name]
    assert point == pytest.approx(value, abs=1e-9) and lo < point < hi
  # Paired: the jumpstart difference is 0.45 in every resample.
  assert fast['vs_same_network']['metrics']['jumpstart'] == pytest.approx(
      [0.45] * 3, abs=1e-9)
  assert b['rows'][1]['transfer_ratio'] == [1.0, 1.0, 1.0]  # PPO itself.
  assert b['improvement']['fast']['late'][0] == 1.0  # By area.
  # By final success: late (0.8), then fast and ppo (0.6 each: by area).
  final = _board(tmp_path, rank_by='final')
  assert [r['method'] for r in final['rows']] == ['late', 'fast', 'ppo']
  assert final['improvement']['late']['fast'][0] == 1.0
  # Time to threshold at 0.3: fast at 0.1, ppo at 0.3, late at
  # 0.5 + (0.3 - 0.1) / (0.4 - 0.1) * 0.2 = 0.633: lower is better.
  ttt = _board(tmp_path, rank_by='time_to_threshold')
  assert [r['method'] for r in ttt['rows']] == ['fast', 'ppo', 'late']
  assert ttt['rows'][2]['time_to_threshold'][0] == pytest.approx(
      0.5 + 0.2 / 0.3 * 0.2, abs=0.01)
  # P(fast reaches it sooner than late) is 1; the profile at tau = 0.5 of
  # the budget: every fast and ppo run got there before, no late one.
  assert ttt['improvement']['fast']['late'][0] == 1.0
  k = ttt['thresholds'].index(0.5)
  assert [ttt['profiles'][m][k] for m in ('fast', 'ppo', 'late')] == [1, 1, 0]
  # --threshold: at 0.65 only late (0.8 in the end) gets there, at
  # 0.7 + (0.65 - 0.4) / 0.4 * 0.2 = 0.825; the others are censored at 1.
  high = _board(tmp_path, rank_by='time_to_threshold', threshold=0.65)
  assert high['threshold'] == 0.65
  assert [(r['method'], r['reached']) for r in high['rows']] == [
      ('late', 1.0), ('fast', 0.0), ('ppo', 0.0)]
  assert high['rows'][0]['time_to_threshold'][0] == pytest.approx(
      0.825, abs=0.01)
  assert high['rows'][1]['time_to_threshold'] == [1.0, 1.0, 1.0]


def test_rank_by_final_is_the_board_as_it_ranked_before():
  """The shipped references by final success: the board the README
  quoted before the area ranked it (25 rows in 11 groups, 28 in 10)."""
  boards = {b['tier']: b for b in board_lib.build(
      board_rows.reference_inputs(), rank_by='final')}
  paper, ladder = boards['paper'], boards['ladder']
  assert (len(paper['rows']), paper['groups']) == (25, 11)
  assert (len(ladder['rows']), ladder['groups']) == (28, 10)
  assert paper['rows'][0]['method'] == 'modular_critic_smp'
  assert round(paper['rows'][0]['final'][0], 2) == 0.88
  finals = [r['final'][0] for r in paper['rows']]
  assert finals == sorted(finals, reverse=True)
  # By area the same rows split into more groups.
  by_area = {b['tier']: b for b in board_lib.build(
      board_rows.reference_inputs())}
  assert by_area['paper']['groups'] > paper['groups']


def test_a_result_without_per_run_phases_is_refused_naming_its_file(tmp_path):
  entries = [_entry(t, 'ppo', _shifted(CURVES['ppo'])) for t in LADDER]
  entries += [_entry(t, 'old', _shifted(CURVES['fast'])) for t in LADDER]
  for e in entries[4:]:
    del e['phases']['success_per_run']
  path = tmp_path / 'old.json'
  path.write_text(json.dumps({'experiment': 'ladder', 'results': entries}))
  (b,) = board_lib.build([str(path)], reps=REPS)
  why = b['unranked']['old (yours)' if 'old (yours)' in b['unranked']
                      else 'old']['why']
  assert str(path) in why and 'no per-run phases' in why


def _cli(args, cwd):
  return subprocess.run([sys.executable, '-m', 'launch.leaderboard', *args],
                        cwd=cwd, capture_output=True, text=True, check=False,
                        env=dict(os.environ, PYTHONPATH=ROOT))


@pytest.mark.parametrize('flag', ['--rank_by=best', '--threshold=1',
                                  '--threshold=zero'])
def test_cli_refuses_bad_metric_flags_in_one_line(tmp_path, flag):
  proc = _cli(['--references', flag, '--out=board'], tmp_path)
  assert proc.returncode != 0
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert 'valid' in proc.stderr
  assert not (tmp_path / 'board').exists()


def test_a_tiny_sweep_keeps_20_point_curves_and_reports_the_metrics(tmp_path):
  """A new result holds each run's 20-point curve, binned by the episodes'
  starts (each env's episodes follow one another without a gap), and its
  report gives every metric and the verdicts against PPO."""
  workdir = tmp_path / 'wd'
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
       '--config.num_seeds=2', '--config.episodes=40',
       '--config.targets=reacher3/g', '--config.methods=ppo,shaping',
       '--config.ppo.rollout_length=16', '--config.ppo.update_epochs=1',
       '--config.ppo.num_envs=4', f'--workdir={workdir}'],
      cwd=tmp_path, capture_output=True, text=True, check=False,
      env=dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=ROOT))
  assert proc.returncode == 0, proc.stderr[-2000:]
  report = json.loads((workdir / 'report.json').read_text())
  for entry in report['results']:
    curve = entry['curve']
    assert curve['points'] == 20 and curve['order'] == 'start'
    assert np.asarray(curve['success']).shape == (2, 20)
    assert np.asarray(curve['reward']).shape == (2, 20)
  (path,) = [p for p in (workdir / 'runs').iterdir() if '__ppo__' in p.name]
  record = json.loads(path.read_text())
  (ppo,) = [e for e in report['results'] if e['method'] == 'ppo']
  for run, (starts, envs, lengths, success) in enumerate(zip(
      record['starts'], record['envs'], record['lengths'], record['success'],
      strict=True)):
    # The curve, worked from the record: the episodes that began before
    # the earliest step at which an env's episode was cut off, by start
    # then env, in 20 parts.
    ends = {}
    for s, e, n in zip(starts, envs, lengths, strict=True):
      ends[e] = max(ends.get(e, 0), s + n)
    cut = min(ends.values())
    kept = [x for s, e, x in sorted(zip(starts, envs, success, strict=True))
            if s < cut]
    assert 20 <= len(kept) <= 40
    np.testing.assert_allclose(
        ppo['curve']['success'][run],
        [np.mean(p) for p in np.array_split(kept, 20)], atol=1e-6)
    for env in range(4):
      mine = sorted((s, n) for s, e, n in zip(starts, envs, lengths,
                                              strict=True) if e == env)
      assert mine[0][0] == 0
      for (s, n), (s_next, _) in zip(mine[:-1], mine[1:], strict=True):
        assert s_next == s + n
  assert set(report['metrics']['reacher3/g']) == {'ppo', 'shaping'}
  assert report['metrics']['reacher3/g']['ppo']['threshold'] == 0.7
  words = {(v['method'], v['metric']) for v in report['metric_verdicts']}
  assert words == {('shaping', m) for m in metrics.METRICS}
  text = (workdir / 'report.md').read_text()
  assert '## Transfer metrics' in text and 'time to threshold (at 0.7)' in text


def test_a_row_of_too_few_runs_gets_no_interval_and_is_never_first(tmp_path):
  """A 1-run row ranks by its point, but it leads nothing: the summary's
  "first" is the first grouped row, and against PPO on its network it
  gets no interval (the guard the groups have, `stats.MIN_RUNS`)."""
  from launch.scoring import board_render  # pylint: disable=import-outside-toplevel
  entries = [_entry(t, m, _shifted(c)) for t in LADDER
             for m, c in CURVES.items()]
  entries += [_entry(t, 'one', [[0.9] * 5]) for t in LADDER]
  path = tmp_path / 'r.json'
  path.write_text(json.dumps({'experiment': 'ladder', 'results': entries}))
  (b,) = board_lib.build([str(path)], reps=REPS, budget_check=False)
  assert b['rows'][0]['method'] == 'one' and b['rows'][0]['group'] is None
  same = b['rows'][0]['vs_same_network']
  assert same['metrics'] is None and same['difference'] is None
  assert 'fewer than the 5' in same['too_few']
  assert b['rows'][0]['transfer_ratio'] is None
  line = board_render.summary([b]).splitlines()[0]
  assert 'first fast ' in line and 'first one' not in line
  assert 'no interval vs ppo' in board_render.markdown([b])
  # Every row too few: none is first, and the summary says why.
  path.write_text(json.dumps({'experiment': 'ladder', 'results': [
      _entry(t, m, [c]) for t in LADDER for m, c in CURVES.items()]}))
  (b,) = board_lib.build([str(path)], reps=REPS, budget_check=False)
  assert 'none in a group (each has fewer than 5 runs' in (
      board_render.summary([b]))

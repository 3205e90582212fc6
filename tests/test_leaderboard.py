"""The leaderboard: rliable's statistics against hand-worked numbers, groups
by paired differences (chaining included), tiers by their targets, rows
combined across inputs, refusals, and the CLI from a user's own folder with
the tier config's sweep as one more row."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from launch.scoring import board as board_lib
from launch.scoring import board_render
from launch.scoring import board_rows
from launch.scoring import improvement
from launch.scoring import stats
from tests.test_launch import ROOT
from tests.test_readme import markdown_modules

LADDER = ('insert5/g', 'insert5/g_prime', 'insert6/g', 'insert6/g_prime')
PAPER = board_rows.paper_targets()
BUDGET = {'paper': 1000, 'ladder': 600}
REPS = 2000  # Enough for these tests' made-up data.


def _entries(finals, targets, episodes, seeds=None, protocol='paper'):
  out = []
  for target in targets:
    for method, runs in finals.items():
      runs = list(runs(target) if callable(runs) else runs)
      run_seeds = list(seeds or range(len(runs)))
      out.append({'target': target, 'method': method, 'protocol': protocol,
                  'num_seeds': len(runs), 'episodes': episodes,
                  'time_limit': 2.0, 'budget_unit': 'episodes',
                  'job_seeds': [run_seeds],
                  'phases': {'success_per_run': [[r] * 5 for r in runs]},
                  'final_success': {'per_run': runs}})
  return out


def _report(path, finals, experiment='ladder', targets=LADDER, episodes=None,
            seeds=None, config=None):
  """A report.json where method m's runs end with success finals[m]."""
  episodes = episodes or BUDGET['paper' if targets[0] in PAPER else 'ladder']
  data = {'experiment': experiment,
          'results': _entries(finals, targets, episodes, seeds)}
  if config is not None:
    data['config'] = config
  path.write_text(json.dumps(data))
  return str(path)


def _twenty(center, spread=0.1, offset=0.0):
  return list(np.round(np.linspace(center - spread, center + spread, 20)
                       + offset, 4))


# -- rliable's statistics ------------------------------------------------------

def test_aggregate_iqm_pools_runs_and_tasks():
  # Pooled and sorted: 0, .2, .2, .4, .4, .4, .4, 1; the middle half's mean
  # is .35. The mean of the tasks' own IQMs would be (.2 + .4) / 2 = .3.
  point, lo, hi = stats.aggregate_iqm([[0, 0.2, 0.2, 1], [0.4] * 4],
                                      reps=500)
  assert point == pytest.approx(0.35)
  assert lo <= point <= hi


def test_aggregate_iqm_interval_hand_worked_with_other_run_counts():
  # Task 1's runs [0, 1], task 2's one run 0.5: 3 pooled runs, so the IQM
  # trims int(0.75) = 0 each side and is their mean. Within each task a
  # resample of task 1 is {0, 0}, {0, 1} or {1, 1} (1/4, 1/2, 1/4) beside
  # task 2's 0.5: IQMs 1/6, 1/2 and 5/6, so the 95% interval is exactly
  # (1/6, 5/6). A resample of the 3 pooled runs would draw {0, 0, 0} one
  # time in 27 (above 2.5%), putting the low end at 0, and {1, 1, 1} the
  # high end at 1; one that weighed tasks equally would give a point of
  # (0.5 + 0.5) / 2 all the same, but other bounds (1/4, 3/4).
  assert stats.aggregate_iqm([[0.0, 1.0], [0.5]], reps=500) == pytest.approx(
      (0.5, 1 / 6, 5 / 6))


def test_paired_difference_of_a_constant_shift_is_exact():
  a = [_twenty(0.6, 0.3), _twenty(0.5, 0.3)]
  b = [list(np.asarray(x) - 0.05) for x in a]
  diff, lo, hi = stats.aggregate_iqm_difference(a, b, paired=True, reps=500)
  # Every paired resample shifts every run by 0.05: so does its IQM.
  assert (diff, lo, hi) == pytest.approx((0.05, 0.05, 0.05))
  # Unpaired, the same runs give an interval that holds 0.
  _, lo, hi = stats.aggregate_iqm_difference(a, b, paired=False, reps=500)
  assert lo < 0 < hi


def test_paired_difference_refuses_runs_that_do_not_pair():
  with pytest.raises(ValueError, match=r'seeds are \[0, 1\] and \[0, 2\]'):
    stats.aggregate_iqm_difference([[0.1, 0.2]], [[0.1, 0.2]],
                                   seeds=([[0, 1]], [[0, 2]]))
  with pytest.raises(ValueError, match='same runs of both'):
    stats.aggregate_iqm_difference([[0.1, 0.2]], [[0.1]])


def test_probability_of_improvement_hand_worked():
  # x = [1, 1] against y = [1, 0]: ties half, so (.5 + 1 + .5 + 1) / 4.
  p, lo, hi = improvement.probability_of_improvement([[1, 1]], [[1, 0]], reps=500)
  assert p == pytest.approx(0.75) and lo <= p <= hi
  # Averaged over tasks: 1 on the first, 0 on the second.
  p, _, _ = improvement.probability_of_improvement([[1, 1], [0, 0]],
                                             [[0, 0], [1, 1]], reps=10)
  assert p == pytest.approx(0.5)


def test_probability_of_improvement_resamples_as_brute_force():
  """The count form w^T K v / (n m) is the mean over all pairs of the
  resampled runs, resample by resample."""
  rng = np.random.default_rng(3)
  x, y = rng.random(7), rng.random(5).round(1)
  wins = (x[:, None] > y[None]) + 0.5 * (x[:, None] == y[None])
  counts_x = improvement._resample_counts(rng, 7, 50)  # pylint: disable=protected-access
  counts_y = improvement._resample_counts(rng, 5, 50)  # pylint: disable=protected-access
  fast = ((counts_x @ wins) * counts_y).sum(1) / 35
  for k in range(50):
    rx, ry = np.repeat(x, counts_x[k]), np.repeat(y, counts_y[k])
    brute = ((rx[:, None] > ry[None]) + 0.5 * (rx[:, None] == ry[None])
             ).mean()
    assert fast[k] == pytest.approx(brute)


def test_profile_and_its_band_hand_worked():
  taus = [0.0, 0.25, 0.5]
  runs = [[0.1, 0.3, 0.6, 0.6], [0.5] * 4]
  # Task 1: 4, 3, 2 of 4 runs above; task 2: 4, 4, 0 of 4.
  assert improvement.performance_profile(runs, taus).tolist() == pytest.approx(
      [1.0, 0.875, 0.25])
  lo, hi = improvement.performance_profile_band(runs, taus, reps=500)
  # Within each task, a resample of task 1's 4 runs has k above tau with k
  # binomial (4, p) and task 2's fraction is fixed, so the band's value is
  # (k / 4 + task 2's) / 2. At tau 0: 1 in every resample. At 0.25 (p =
  # 3/4): P(k <= 0) = 1/256 is below 2.5% and P(k <= 1) = 13/256 above, so
  # the low end is (1/4 + 1) / 2 = 0.625; k = 4 has P = 81/256, so the
  # high end is 1. At 0.5 (p = 1/2, task 2's 0.5 is not above 0.5): k = 0
  # and k = 4 each 1/16, so (0, 0.5). A pooled (unstratified) resample of
  # the 8 runs, 2 of them above 0.5, has 5 or more above 2.7% of the time:
  # a high end of 5/8 there. Counting a run equal to tau as above would
  # lift the band at 0.5 (task 2's runs are 0.5).
  np.testing.assert_allclose(lo, [1.0, 0.625, 0.0])
  np.testing.assert_allclose(hi, [1.0, 1.0, 0.5])


# -- groups --------------------------------------------------------------------

def _groups(scores, seeds=None):
  rows = [{'method': m} for m in scores]
  seeds = seeds or {m: [list(range(len(t))) for t in s]
                    for m, s in scores.items()}
  n = board_lib.assign_groups(rows, scores, seeds, reps=REPS)
  return [r['group'] for r in rows], n, rows


def _marginal(runs):
  return stats.aggregate_iqm(runs, reps=REPS)[1:]


def test_overlapping_intervals_that_differ_paired_are_two_groups():
  a = [_twenty(0.7, 0.2)]
  b = [list(np.asarray(a[0]) - 0.04)]
  # Their marginal intervals overlap (the former rule: one group) ...
  assert _marginal(b)[1] > _marginal(a)[0]
  # ... but run k of b is run k of a minus 0.04: the paired test separates.
  groups, n, rows = _groups({'a': a, 'b': b})
  assert groups == [1, 2] and n == 2
  assert rows[1]['paired'] and rows[1]['vs_leader'] == pytest.approx(
      [0.04, 0.04, 0.04])


def test_a_chain_of_overlaps_still_splits_from_the_leader():
  rng = np.random.default_rng(0)
  a = [_twenty(0.7, 0.15)]
  noise = rng.permutation(np.tile([-0.08, 0.08], 10))
  b = [list(np.asarray(a[0]) - 0.02 + noise)]  # Not told apart from a.
  c = [list(np.asarray(a[0]) - 0.06)]          # a minus 0.06, run by run.
  # Each neighbour's marginal interval overlaps the next (single linkage
  # would chain a, b and c into one group).
  assert _marginal(b)[1] > _marginal(a)[0]
  assert _marginal(c)[1] > _marginal(b)[0]
  groups, n, rows = _groups({'a': a, 'b': b, 'c': c})
  assert rows[1]['vs_leader'][1] < 0 < rows[1]['vs_leader'][2]
  # c is compared with the group's leader a, not with its neighbour b.
  assert groups == [1, 1, 2] and n == 2


def test_an_entry_of_too_few_runs_is_never_a_group_of_its_own():
  # One run a target: the paired interval collapses to a point (0.79
  # against the leader's run 0 gives one number), which would open a
  # group. It is ranked but ungrouped, and the rows below it are grouped
  # as without it (`b`, the leader's equal, stays in group 1).
  scores = {'a': [np.array(_twenty(0.8))] * 2, 'one': [np.array([0.79])] * 2,
            'b': [np.array(_twenty(0.8))] * 2}
  seeds = {'a': [list(range(20))] * 2, 'one': [[0]] * 2,
           'b': [list(range(20))] * 2}
  rows = [{'method': m} for m in ('a', 'one', 'b')]
  groups = board_lib.assign_groups(rows, scores, seeds, reps=REPS)
  assert [r['group'] for r in rows] == [1, None, 1]
  assert groups == 1
  assert rows[1]['vs_leader'] is None and 'fewer than the 5' in (
      rows[1]['ungrouped'])
  # The case: two one-run entries, 0.80 against 0.79. Unguarded,
  # the paired interval is the point [+0.01, +0.01] and the second opens a
  # group of its own; guarded, neither is grouped.
  scores.update(x=[np.array([0.80])] * 2)
  seeds.update(x=[[0]] * 2)
  old = board_lib.stats.MIN_RUNS
  board_lib.stats.MIN_RUNS = 1
  try:
    unguarded = [{'method': m} for m in ('x', 'one')]
    board_lib.assign_groups(unguarded, scores, seeds, reps=REPS)
  finally:
    board_lib.stats.MIN_RUNS = old
  assert [r['group'] for r in unguarded] == [1, 2]
  assert unguarded[1]['vs_leader'] == pytest.approx([0.01] * 3)
  guarded = [{'method': m} for m in ('x', 'one')]
  assert board_lib.assign_groups(guarded, scores, seeds, reps=REPS) == 0
  assert [r['group'] for r in guarded] == [None, None]
  assert board_render._diff_cell(rows[1]).startswith('ungrouped: 1 run(s)')  # pylint: disable=protected-access


def test_disjoint_intervals_are_groups_and_seeds_that_do_not_pair_unpaired():
  a, c = [_twenty(0.8, 0.05)], [_twenty(0.4, 0.05)]
  groups, _, rows = _groups({'a': a, 'c': c},
                            seeds={'a': [list(range(20))],
                                   'c': [list(range(20, 40))]})
  assert groups == [1, 2]
  assert rows[1]['paired'] is False  # Other seeds: the unpaired bootstrap.


# -- tiers, rows, refusals -----------------------------------------------------

def test_ranks_groups_and_improvement(tmp_path):
  path = _report(tmp_path / 'r.json', {
      'best': _twenty(0.85, 0.05), 'good': _twenty(0.84, 0.05),
      'low': _twenty(0.1, 0.05), 'half': _twenty(0.5, 0.05)})
  (board,) = board_lib.build([path], reps=REPS)
  assert board['tier'] == 'ladder' and board['protocol'] == 'paper'
  assert [r['method'] for r in board['rows']] == ['best', 'good', 'half',
                                                  'low']
  # best and good differ by 0.01 on every run: paired, that is a difference.
  assert [r['group'] for r in board['rows']] == [1, 2, 3, 4]
  # The IQM of 80 runs (20 per target, the same on each): the middle half.
  assert board['rows'][0]['final'][0] == pytest.approx(
      np.mean(np.sort(_twenty(0.85, 0.05))[5:15]))
  p = board['improvement']
  assert p['best']['low'] == [1.0, 1.0, 1.0]
  # best beats good on 210 + 10 half-ties of the 400 pairs per target.
  x, y = np.asarray(_twenty(0.85, 0.05)), np.asarray(_twenty(0.84, 0.05))
  expected = ((x[:, None] > y[None]).sum() + 0.5 * (
      x[:, None] == y[None]).sum()) / 400
  assert p['best']['good'][0] == pytest.approx(expected)
  taus = np.asarray(board['thresholds'])
  assert np.asarray(board['profiles']['low'])[taus >= 0.25].max() == 0.0


def test_a_tier_is_its_targets_whatever_the_experiment(tmp_path):
  refs = _report(tmp_path / 'ref.json', {'ppo': _twenty(0.3)})
  mine = _report(tmp_path / 'mine.json', {'heldout:Agent': _twenty(0.5)},
                 experiment='my_heldout_config')
  (board,) = board_lib.build([refs, mine], reference=[True, False],
                               reps=REPS)
  assert board['tier'] == 'ladder'
  assert [r['method'] for r in board['rows']] == ['heldout:Agent', 'ppo']
  assert board['rows'][0]['yours'] and not board['rows'][1]['yours']


def test_one_method_from_four_experiments_is_one_row(tmp_path):
  refs, mine = [], []
  for k, experiment in enumerate(('reacher3', 'reacher4', 'insert3',
                                  'insert4')):
    targets = PAPER[2 * k:2 * k + 2]
    refs.append(_report(tmp_path / f'ref_{experiment}.json',
                        {'ppo': _twenty(0.7)}, experiment, targets))
    mine.append(_report(tmp_path / f'shaping_{experiment}.json',
                        {'heldout:Shaping': _twenty(0.8)}, experiment,
                        targets))
  (board,) = board_lib.build(refs + mine, reference=[True] * 4 + [False] * 4,
                               reps=REPS)
  assert board['tier'] == 'paper' and not board['unranked']
  assert [(r['method'], r['runs']) for r in board['rows']] == [
      ('heldout:Shaping', 160), ('ppo', 160)]
  # Labelled as the user asks.
  boards = board_lib.build(refs + mine, names=['S'] * 4,
                             reference=[True] * 4 + [False] * 4, reps=REPS)
  assert boards[0]['rows'][0]['method'] == 'S'


def test_a_one_run_entry_is_refused_naming_the_way_forward(tmp_path):
  refs = _report(tmp_path / 'ref.json', {'ppo': _twenty(0.3)})
  one = _report(tmp_path / 'one.json', {'mine:Agent': [0.9]}, episodes=10)
  (board,) = board_lib.build([refs, one], reference=[True, False],
                               reps=REPS)
  assert [r['method'] for r in board['rows']] == ['ppo']
  why = board['unranked']['mine:Agent']
  assert why['why'] == ('not at the reference budget: episodes 10 (the '
                        'references: 600); num_seeds 1 (the references: 20)')
  assert why['command'].startswith(
      'python -m launch.run --config=configs/tier.py:ladder '
      '--config.methods=mine:Agent')
  summary = board_render.summary([board])
  assert 'mine:Agent: not ranked: not at the reference budget' in summary
  # An explicit flag ranks it anyway, and the board says so.
  (board,) = board_lib.build([refs, one], reference=[True, False],
                               budget_check=False, reps=REPS)
  assert [r['method'] for r in board['rows']] == ['mine:Agent', 'ppo']
  assert 'budget check is OFF' in board_render.markdown([board])


def test_incomplete_and_mixed_rows_are_refused(tmp_path):
  refs = _report(tmp_path / 'a.json', {'ppo': _twenty(0.5)})
  part = _report(tmp_path / 'b.json', {'mine': _twenty(0.9)},
                 targets=LADDER[:2], config={'ppo': {'lr': 1e-3}})
  rest = _report(tmp_path / 'c.json', {'mine': _twenty(0.9)},
                 targets=LADDER[2:], config={'ppo': {'lr': 3e-4}})
  (board,) = board_lib.build([refs, part], reference=[True, False],
                               reps=REPS)
  assert board['unranked']['mine']['why'] == (
      'on 2 of 4 targets (missing insert6/g, insert6/g_prime)')
  (board,) = board_lib.build([refs, part, rest],
                               reference=[True, False, False], reps=REPS)
  assert board['unranked']['mine']['why'] == (
      'mixes settings across its inputs (ppo differ)')
  assert 'mine (not ranked: mixes settings' in board_render.markdown([board])


def test_a_users_ppo_beside_the_references_and_duplicates(tmp_path):
  refs = _report(tmp_path / 'a.json', {'ppo': _twenty(0.5)})
  mine = _report(tmp_path / 'b.json', {'ppo': _twenty(0.6)})
  (board,) = board_lib.build([refs, mine], reference=[True, False],
                               reps=REPS)
  assert {r['method'] for r in board['rows']} == {'ppo', 'ppo (yours)'}
  with pytest.raises(ValueError, match='comes from two inputs.*--names'):
    board_lib.build([mine, mine], reference=[False, False], reps=REPS)


# -- the CLI, from a user's own folder -----------------------------------------

def _run(args, cwd, module='launch.run'):
  return subprocess.run(
      [sys.executable, '-m', module, *args], capture_output=True, text=True,
      cwd=cwd, check=False,
      env=dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=f'{cwd}:{ROOT}'))


def test_a_plugin_from_the_tier_config_joins_the_ladder_board(tmp_path):
  """docs/plugins.md's path: the plug-in trained on every ladder target by
  configs/tier.py, then ranked beside the references (at a tiny budget,
  with the budget check relaxed by its flag)."""
  # The very commands the README and docs/plugins.md give.
  for doc in ('README.md', os.path.join('docs', 'plugins.md')):
    with open(os.path.join(ROOT, doc)) as f:
      text = f.read()
    assert ('PYTHONPATH=. python -m launch.run --config=configs/tier.py:ladder'
            ' --config.methods=kickstart:Kickstart --workdir=workdir/'
            'kick_ladder') in text, doc
    # The workdir before the flag: `--references WORKDIR` reads as a flag
    # with a value, which it is not.
    assert ('python -m launch.leaderboard workdir/kick_ladder --references '
            '--out=board') in text, doc
  (tmp_path / 'kickstart.py').write_text(markdown_modules()['kickstart.py'])
  proc = _run(['--config=configs/tier.py:ladder',
               '--config.methods=kickstart:Kickstart',
               '--workdir=workdir/kick_ladder', '--config.num_seeds=2',
               '--config.episodes=5', '--config.ppo.rollout_length=16',
               '--config.ppo.update_epochs=1',
               '--config.ppo.num_envs=2'], tmp_path)
  assert proc.returncode == 0, proc.stderr[-3000:]
  proc = _run(['workdir/kick_ladder', '--references', '--out=board'],
              tmp_path, 'launch.leaderboard')
  assert proc.returncode == 0, proc.stderr[-3000:]
  lines = proc.stdout.strip().splitlines()
  assert lines[-1] == ('wrote leaderboard.md, leaderboard.json, '
                       'leaderboard.png, leaderboard_curves.png and '
                       f'leaderboard_cost.png to {tmp_path / "board"}')
  assert any(line.startswith('  kickstart:Kickstart: not ranked: not at the '
                             'reference budget') and 'configs/tier.py:ladder'
             in line for line in lines), lines
  assert len(lines) < 10
  proc = _run(['workdir/kick_ladder', '--references', '--out=board',
               '--nobudget_check'], tmp_path, 'launch.leaderboard')
  assert proc.returncode == 0, proc.stderr[-3000:]
  with open(os.path.join(ROOT, 'baselines', 'scores', 'ladder.json')) as f:
    entries = len({r['method'] for r in json.load(f)['results']}) + 1
  # A tiny budget: last of the references and the entry; its 2 runs a
  # target are too few for a group.
  assert (f'kickstart:Kickstart: rank {entries} of {entries}, ungrouped (2 '
          'run(s) on a target, fewer than the 5 an interval takes)'
          in proc.stdout), proc.stdout
  assert 'P(> ppo)' in proc.stdout
  data = json.loads((tmp_path / 'board' / 'leaderboard.json').read_text())
  tiers = {b['tier']: b for b in data['boards']}
  assert list(tiers) == ['paper', 'ladder']
  ladder = tiers['ladder']
  assert ladder['rank_by'] == 'area' and ladder['threshold'] == 0.3
  mine = ladder['rows'][-1]
  assert mine['yours']
  # Every metric, from the plug-in's 2-run, 5-episode entries, as
  # [point, low, high]; its ratios against MLP PPO (on the board).
  for metric in ('area', 'jumpstart', 'final', 'time_to_threshold'):
    point, lo, hi = mine[metric]
    assert lo <= point <= hi, (metric, mine[metric])
  assert mine['time_to_threshold'][0] <= 1.0 and 0 <= mine['reached'] <= 1
  # Against PPO on its network: no interval from 2 runs a target, as no
  # group (issue 44).
  same = mine['vs_same_network']
  assert same['reference'] == 'ppo' and same['metrics'] is None
  assert same['too_few'].startswith('2 run(s) on a target')
  assert mine['transfer_ratio'] is None and mine['forward_transfer'] is None
  # Its curve is drawn (a row of yours always is), with intervals.
  assert len(mine['curve']) == 5 and all(len(c) == 3 for c in mine['curve'])
  for name in ('leaderboard.png', 'leaderboard_curves.png'):
    assert (tmp_path / 'board' / name).exists()
  text = (tmp_path / 'board' / 'leaderboard.md').read_text()
  assert '**kickstart:Kickstart**' in text and 'time to threshold' in text


def test_cli_refuses_nothing_to_rank_in_one_line(tmp_path):
  proc = _run([], tmp_path, 'launch.leaderboard')
  assert proc.returncode != 0 and proc.stderr.strip().count('\n') == 0
  assert '--references' in proc.stderr
  assert not (tmp_path / 'leaderboard.md').exists()


def test_the_figure_says_nobudget_check_and_shows_a_row_at_zero(
    tmp_path, monkeypatch):
  from launch.scoring import board_plots  # pylint: disable=import-outside-toplevel
  from launch.scoring import plots  # pylint: disable=import-outside-toplevel
  refs = _report(tmp_path / 'a.json', {'ppo': _twenty(0.5),
                                       'dead': [0.0] * 20})
  (board,) = board_lib.build([refs], reference=[True], budget_check=False,
                             reps=REPS)
  figures = []
  # The figure itself, before it is written, to read what it draws.
  monkeypatch.setattr(plots, 'save', lambda fig, path: figures.append(fig))
  board_plots.plot([board], str(tmp_path / 'b.png'))
  ranking = figures[0].axes[0]
  assert '--nobudget_check' in ranking.get_title(loc='left')
  # The row at 0: its dot is drawn past the axis edge, not clipped away.
  at_zero = [line for line in ranking.get_lines()
             if list(line.get_xdata()) == [0.0] and line.get_marker() == 'o']
  assert at_zero and not at_zero[0].get_clip_on()
  (board,) = board_lib.build([refs], reference=[True], reps=REPS)
  board_plots.plot([board], str(tmp_path / 'c.png'))
  assert 'budget' not in figures[1].axes[0].get_title(loc='left')
  plots.pyplot().close('all')

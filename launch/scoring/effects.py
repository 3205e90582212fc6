"""The paper's Tables III and IV judged cell by cell, by effect size.

For every cell where the paper's table shows a method differing from PPO
(each alpha of the proposed agent, and PTF, in each of the five phases) our
difference (the method's success minus PPO's, averaged over the table's
four tasks, each task's value the mean over its runs) is set beside the
paper's (its method row minus its PPO row), with a 95% stratified
bootstrap interval (`stats.stratified_mean_diff`; paired by default: run k
of every method shares seed k, which is checked against the runs' recorded
seeds, `results.entry_seeds`, and refused where they differ):
- "at the paper's size": our interval excludes 0 and holds the paper's
  difference;
- "same direction, smaller" or "same direction, larger": the interval
  excludes both 0 and the paper's value, on the paper's side of 0;
- "inconclusive": the interval holds both 0 and the paper's value, so it
  tells neither from the other (never "at the paper's size": an interval
  that holds 0 does not show a difference of any size);
- "no difference": the interval holds 0 but not the paper's value;
- "opposite": the interval excludes 0, on the other side.
A cell whose paper difference is within `NO_DIFFERENCE` of 0 (the tables
round to 0.01) shows no difference: it is judged "no difference, as the
paper" where our interval holds 0, and "a difference the paper does not
show" where it excludes 0.
"""

import numpy as np

import baselines
from launch.scoring import results as results_lib
from launch.scoring import stats

METHODS = ('apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75', 'apgt_a1', 'ptf')
PHASES = (20, 40, 60, 80, 100)
# A paper difference this small shows none (two cells rounded to 0.01).
NO_DIFFERENCE = 0.02
AT_SIZE = "at the paper's size"
INCONCLUSIVE = 'inconclusive'


def verdict(paper, lo, hi):
  """The effect-size verdict of one cell (see the module docstring)."""
  holds_zero = lo <= 0 <= hi
  if abs(paper) <= NO_DIFFERENCE:
    return ('no difference, as the paper' if holds_zero else
            'a difference the paper does not show')
  if holds_zero:
    # Checked before the paper's value: a wide interval holding both 0 and
    # the paper's difference cannot say the difference is there at all.
    return INCONCLUSIVE if lo <= paper <= hi else 'no difference'
  if lo <= paper <= hi:
    return AT_SIZE
  if (lo > 0) != (paper > 0):
    return 'opposite'
  # The interval lies on the paper's side of 0, and not over its value.
  return ('same direction, smaller' if max(abs(lo), abs(hi)) < abs(paper)
          else 'same direction, larger')


def _per_run(results, method, targets, phase):
  by_key = {(r['target'], r['method']): r for r in results}
  missing = [t for t in targets if (t, method) not in by_key]
  if missing:
    raise ValueError(f'No {method} runs for {", ".join(missing)}; give the '
                     'reports of all four experiments of the table.')
  return [np.asarray(by_key[(t, method)]['phases']['success_per_run'])[
      :, phase] for t in targets]


def _seeds(results, method, targets):
  """The seeds of `method`'s runs on each target, in their scores' order."""
  by_key = {(r['target'], r['method']): r for r in results}
  return [results_lib.entry_seeds(by_key[(t, method)]) for t in targets]


def difference(results, method, targets, phase, paired=True,
               reference='ppo'):
  """(difference, lo, hi) of `method`'s success minus `reference`'s (PPO's;
  `ppo_smp` to judge an SMP row on its own network) in `phase` (0-4),
  averaged over `targets` (`stats.stratified_mean_diff`).

  Raises:
    ValueError: for a target without runs of either, or, `paired`, runs
      whose seeds differ (one line naming the method and the target).
  """
  ours = _per_run(results, method, targets, phase)
  ppo = _per_run(results, reference, targets, phase)
  seeds = None
  if paired:
    seeds = (_seeds(results, method, targets),
             _seeds(results, reference, targets))
    # Checked here too, with the targets' names: stratified_mean_diff's own
    # check names a task by its position only.
    try:
      stats.check_paired_seeds(*seeds, tasks=targets)
    except ValueError as err:
      raise ValueError(f'{method} against {reference}: {err}') from None
  return stats.stratified_mean_diff(ours, ppo, paired=paired, seeds=seeds)


def cells(results, paired=True):
  """Rows {table, phase, method, paper, ours, ci95, verdict}, for every
  table whose four targets the results hold, and every method they hold
  there beside PPO."""
  rows = []
  have = {(r['target'], r['method']) for r in results}
  for table, spec in baselines.paper_tables().items():
    targets = spec['targets']
    if not all((t, 'ppo') in have for t in targets):
      continue
    paper_ppo = np.asarray(spec['rows']['ppo']['success'])
    for method in METHODS:
      if not all((t, method) in have for t in targets):
        continue
      # Rounded as the tables are: 0.97 - 0.99 is -0.02, not -0.020...02.
      paper = (np.asarray(spec['rows'][method]['success'])
               - paper_ppo).round(4)
      for k, phase in enumerate(PHASES):
        ours, lo, hi = difference(results, method, targets, k, paired)
        rows.append({'table': table, 'phase': phase, 'method': method,
                     'paper': float(paper[k]), 'ours': ours,
                     'ci95': [lo, hi],
                     'verdict': verdict(float(paper[k]), lo, hi)})
  if not rows:
    raise ValueError('The inputs hold no table\'s four targets with PPO; '
                     'give the reports of reacher3 and reacher4 (Table III) '
                     'or insert3 and insert4 (Table IV).')
  return rows


def summary(rows):
  """{table: (cells at the paper's size, inconclusive cells, cells where
  the paper shows a difference, all cells)}."""
  out = {}
  for row in rows:
    at, unsure, shown, total = out.get(row['table'], (0, 0, 0, 0))
    differs = abs(row['paper']) > NO_DIFFERENCE
    out[row['table']] = (at + (row['verdict'] == AT_SIZE),
                         unsure + (row['verdict'] == INCONCLUSIVE),
                         shown + differs, total + 1)
  return out


def markdown(rows, paired=True):
  """Per table: each cell, the paper's difference beside ours."""
  lines = []
  for table, (at, unsure, shown, total) in summary(rows).items():
    # Inconclusive cells are named beside the count: they are neither at
    # the paper's size nor evidence against it.
    unsure_text = (f'; {unsure} inconclusive (our interval holds both 0 and '
                   "the paper's value)" if unsure else '')
    lines += [f'### Table {table}, cell by cell', '',
              f'{at} of the {shown} cells where the paper shows a difference '
              f'from PPO reproduce at its size{unsure_text} ({total} cells '
              'in all).', '',
              '| method | phase | paper | ours [95% CI] | verdict |',
              '|---|---:|---:|---:|---|']
    for r in rows:
      if r['table'] == table:
        lines.append(f'| {r["method"]} | {r["phase"]}% | {r["paper"]:+.2f} | '
                     f'{r["ours"]:+.3f} [{r["ci95"][0]:+.3f}, '
                     f'{r["ci95"][1]:+.3f}] | {r["verdict"]} |')
    lines.append('')
  lines.append('Success minus PPO\'s, averaged over the table\'s four tasks; '
               '95% stratified bootstrap, '
               + ('paired (run k of each method shares seed k).' if paired
                  else 'unpaired (each method\'s runs drawn independently).'))
  return '\n'.join(lines) + '\n'

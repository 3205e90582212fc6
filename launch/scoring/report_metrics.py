"""The report's transfer metrics: per target, each method's area, jumpstart,
final success and time to threshold (`launch.scoring.metrics`), and its
verdict against PPO on the same network on each of them.

The board reads the same metrics pooled over a tier's targets; a report
reads them per target, as its other tables, with the verdicts' own
unpaired bootstrap (`stats.iqm_difference`, 2000 resamples).
"""

import collections

import numpy as np

from configs import tiers
from launch.scoring import board_rows
from launch.scoring import compare
from launch.scoring import metrics as metrics_lib
from launch.scoring import names as names_lib
from launch.scoring import results as results_lib
from launch.scoring import stats

LABELS = {'area': 'area', 'jumpstart': 'jumpstart', 'final': 'final success',
          'time_to_threshold': 'time to threshold'}
_REPS = 2000  # As the report's other intervals.


def _base(method):
  return method.split(' [')[0]


def target_metrics(results, experiment=None, threshold=None):
  """{target: {method: {metric: [IQM, lo, hi], 'reached', 'threshold',
  'runs', 'per_run': {metric: [runs]}}}} of the entries with per-run
  phases (others are skipped: a report made before they were kept).

  `threshold` overrides each target's tier's (`configs.tiers`)."""
  out = collections.defaultdict(dict)
  for r in results:
    phases = metrics_lib.phase_matrix(r)
    if phases is None or not np.isfinite(phases).all():
      continue
    level = threshold if threshold is not None else tiers.threshold_of(
        board_rows.tier_of(r['target'], experiment))
    per_run = metrics_lib.per_run(
        phases, level, results_lib.phase_scores(r, results_lib.NUM_PHASES - 1))
    row = {m: list(stats.aggregate_iqm([per_run[m]], reps=_REPS))
           for m in metrics_lib.METRICS}
    row.update(reached=float(metrics_lib.time_to_threshold(phases, level)[1].mean()),
               threshold=level, runs=len(phases),
               per_run={m: np.round(v, 6).tolist() for m, v in per_run.items()})
    out[r['target']][r['method']] = row
  return dict(out)


def metric_verdicts(results, table):
  """Each method against PPO on its network, on each metric and target:
  [{target, method, reference, metric, difference, ci95, verdict}], for
  the targets where that PPO ran with the same settings. For time to
  threshold a negative difference is faster: its verdict's 'better' and
  'worse' are read that way."""
  entries = {(r['target'], r['method']): r for r in results}
  rows = []
  for target, methods in table.items():
    for method, row in methods.items():
      label = method[len(_base(method)):]
      reference = names_lib.same_network_ppo(_base(method)) + label
      ref = methods.get(reference)
      if (ref is None or reference == method or compare.settings_difference(
          entries[(target, method)], entries[(target, reference)])):
        continue
      for m in metrics_lib.METRICS:
        a, b = row['per_run'][m], ref['per_run'][m]
        diff, lo, hi = stats.iqm_difference(a, b)
        word = stats.verdict(lo, hi, len(a), len(b))
        if m in metrics_lib.LOWER_IS_BETTER:
          word = {'better': 'worse', 'worse': 'better'}.get(word, word)
        rows.append({'target': target, 'method': method,
                     'reference': reference, 'metric': m,
                     'difference': diff, 'ci95': [lo, hi], 'verdict': word})
  return rows


def _cell(v):
  return f'{v[0]:.2f} [{v[1]:.2f}, {v[2]:.2f}]'


def markdown(table, verdicts):
  """`## Transfer metrics`: a table per target, and the verdicts."""
  if not table:
    return []
  lines = ['## Transfer metrics', '',
           'Each run read from its five phases: area, the mean of the five '
           '(the area under its success curve); jumpstart, the first; final '
           'success, the last; time to threshold, the fraction of the budget '
           'at which its curve (linear between the phases\' midpoints) first '
           'reaches the threshold, censored at 1.0 where it never does '
           '(lower is better). IQM over runs [95% bootstrap CI].', '']
  for target, methods in table.items():
    level = next(iter(methods.values()))['threshold']
    lines += [f'### {target}', '',
              '| method | ' + ' | '.join(
                  f'{LABELS[m]}' + (f' (at {level:g})' if m ==
                                    'time_to_threshold' else '')
                  for m in metrics_lib.METRICS) + ' | runs |',
              '|---|' + '---|' * len(metrics_lib.METRICS) + '---:|']
    for method in sorted(methods, key=lambda m: _base(m) != 'ppo'):
      row = methods[method]
      cells = [_cell(row[m]) for m in metrics_lib.METRICS]
      cells[-1] += f' ({row["reached"]:.0%} reached)'
      lines.append(f'| {method} | ' + ' | '.join(cells)
                   + f' | {row["runs"]} |')
    lines.append('')
  if verdicts:
    lines += ['Verdicts against PPO on the same network, per metric (the '
              'method minus PPO [95% CI], and the word; for time to '
              'threshold, "better" is sooner):', '',
              '| target | method | reference | ' + ' | '.join(
                  LABELS[m] for m in metrics_lib.METRICS) + ' |',
              '|---|---|---|' + '---|' * len(metrics_lib.METRICS)]
    by_pair = collections.defaultdict(dict)
    for v in verdicts:
      by_pair[(v['target'], v['method'], v['reference'])][v['metric']] = v
    for (target, method, reference), cells in by_pair.items():
      lines.append(f'| {target} | {method} | {reference} | ' + ' | '.join(
          f'{cells[m]["difference"]:+.2f} [{cells[m]["ci95"][0]:+.2f}, '
          f'{cells[m]["ci95"][1]:+.2f}] {cells[m]["verdict"]}'
          for m in metrics_lib.METRICS) + ' |')
    lines.append('')
  return lines

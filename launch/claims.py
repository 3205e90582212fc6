"""A verdict on every claim of the paper's Sec. IV, from the four experiments.

    python -m launch.claims WORKDIR_OR_REPORT.json ... [--out=DIR]

The inputs are the reports (or workdirs) of reacher3, reacher4, insert3 and
insert4. Each claim compares a method with PPO on one of the paper's tables
(III: the four reacher tasks; IV: the four insert tasks) in one phase, the
paper's way: success averaged over the table's four tasks, each task's
value the mean over its runs. The 95% interval of the difference is a
stratified bootstrap: in every resample each method's runs are drawn with
replacement within each task, independently (`stats.stratified_mean_diff`).
A claim is reproduced where the interval lies on the claimed side of 0, and
not reproduced where it lies on the other side ("the opposite") or holds 0
("no difference"); a group of claims
(e.g. "alpha 0.25, 0.5, 0.75 beat PPO") is partly reproduced where only
some of its members are. Source selection is judged on the shares of the
phase that holds episode 500 (the paper: the right source "within about 500
episodes"), as point estimates over all runs' updates.
"""

import json
import os

from absl import app
from absl import flags
import numpy as np

import baselines
from hetero_suite import atomic
from launch import results as results_lib
from launch import stats

# {table: the four targets it averages}, from baselines/paper_tables.json.
TABLES = {name: tuple(t['targets'])
          for name, t in baselines.paper_tables().items()}
PHASES = {'40%': 1, 'end': 4}
# (claim, method, sign): sign +1 claims the method beats PPO, -1 that it is
# worse.
CLAIMS = (
    ('alpha 0.25, 0.5 and 0.75 beat PPO', ('apgt_a0.25', 'apgt_a0.5',
                                           'apgt_a0.75'), +1, ('40%', 'end')),
    ('alpha = 1 is worse than PPO', ('apgt_a1',), -1, ('end',)),
    ('PTF is worse than PPO', ('ptf',), -1, ('end',)),
)
SELECTION_METHOD = 'apgt_a0.5'


def _per_run(results, method, targets, phase):
  by_key = {(r['target'], r['method']): r for r in results}
  missing = [t for t in targets if (t, method) not in by_key]
  if missing:
    raise ValueError(f'No {method} runs for {", ".join(missing)}; give the '
                     'reports of all four experiments.')
  return [np.asarray(by_key[(t, method)]['phases']['success_per_run'])[
      :, phase] for t in targets]


def judge(results):
  """Rows {claim, table, phase, method, difference, ci95, verdict}."""
  rows = []
  for claim, methods, sign, phases in CLAIMS:
    for table, targets in TABLES.items():
      for phase in phases:
        ppo = _per_run(results, 'ppo', targets, PHASES[phase])
        for method in methods:
          ours = _per_run(results, method, targets, PHASES[phase])
          diff, lo, hi = stats.stratified_mean_diff(ours, ppo)
          if (lo > 0 if sign > 0 else hi < 0):
            verdict = 'reproduced'
          elif lo > 0 or hi < 0:
            verdict = 'not reproduced: the opposite'
          else:
            verdict = 'not reproduced: no difference'
          rows.append({'claim': claim, 'table': table, 'phase': phase,
                       'method': method, 'difference': diff, 'ci95': [lo, hi],
                       'verdict': verdict})
  return rows


def group_verdicts(rows):
  """{(claim, table): reproduced / partly / not reproduced}."""
  out = {}
  for row in rows:
    out.setdefault((row['claim'], row['table']), []).append(
        row['verdict'] == 'reproduced')
  return {k: ('reproduced' if all(v) else 'partly' if any(v) else
              'not reproduced') for k, v in out.items()}


def selection(results, episodes_at=500):
  """Share of the right sources in the phase holding `episodes_at`."""
  rows = []
  for r in results:
    if r['method'] != SELECTION_METHOD or not r.get('selection'):
      continue
    # The sources on the goal nearest the target's (Sec. IV-B): G1 for g,
    # G1 and G4 for g', which lies between them.
    right = results_lib.right_sources(r['target'], list(r['selection']))
    phase = min(results_lib.NUM_PHASES - 1,
                episodes_at * results_lib.NUM_PHASES // r['episodes'])
    share = sum(r['selection'][s][phase] for s in right)
    rows.append({'target': r['target'], 'right_sources': list(right),
                 'phase': phase, 'share': share,
                 'verdict': 'reproduced' if share > 0.5 else
                            'not reproduced'})
  return rows


def markdown(rows, groups, selection_rows):
  lines = ['| claim | table | phase | method | difference [95% CI] | '
           'verdict |', '|---|---|---|---|---:|---|']
  for r in rows:
    lines.append(f'| {r["claim"]} | {r["table"]} | {r["phase"]} | '
                 f'{r["method"]} | {r["difference"]:+.3f} '
                 f'[{r["ci95"][0]:+.3f}, {r["ci95"][1]:+.3f}] | '
                 f'{r["verdict"]} |')
  lines += ['', '| claim | table | verdict |', '|---|---|---|']
  lines += [f'| {c} | {t} | {v} |' for (c, t), v in groups.items()]
  lines += ['', f'Source selection ({SELECTION_METHOD}; share of the right '
            'sources in the phase holding episode 500):', '',
            '| target | right sources | share | verdict |', '|---|---|---:|---|']
  lines += [f'| {s["target"]} | {", ".join(s["right_sources"])} | '
            f'{s["share"]:.2f} | {s["verdict"]} |' for s in selection_rows]
  return '\n'.join(lines) + '\n'


def main(argv):
  inputs = argv[1:]
  if not inputs:
    raise SystemExit('error: give the reports or workdirs of reacher3, '
                     'reacher4, insert3 and insert4.')
  try:
    results = [r for path in results_lib.resolve_inputs(inputs)
               for r in results_lib.load_input(path)[1]]
    rows = judge(results)
    text = markdown(rows, group_verdicts(rows), selection(results))
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  out = flags.FLAGS.out
  os.makedirs(out, exist_ok=True)
  with atomic.atomic_open(os.path.join(out, 'claims.md'), 'w') as f:
    f.write(text)
  with atomic.atomic_open(os.path.join(out, 'claims.json'), 'w') as f:
    json.dump({'claims': rows, 'selection': selection(results)}, f, indent=1)
  print(text)


if __name__ == '__main__':
  flags.DEFINE_string('out', '.', 'Where claims.md and claims.json go.')
  app.run(main)

"""Deterministic evaluation of a sweep's trained policies: each run's mean
action on fresh episodes of its target (`agents.evaluate`), per target and
method with the IQM and its 95% stratified-bootstrap interval.

`python -m launch.evaluate WORKDIR` runs it on a workdir, and a sweep with
`--config.evaluation_episodes=N` at its end (the report then shows it).
Writes `WORKDIR/evaluation.json` and `evaluation.md`.
"""

import glob
import json
import os

from agents.evaluate import evaluate
from agents.evaluate import load_policy
from hetero_suite import atomic
from launch.scoring import stats


def evaluate_workdir(workdir, episodes=100, methods=None):
  """[{target, method, seeds, success, iqm, ci95}] of a workdir's jobs.

  Raises:
    ValueError: for a path with no checkpoints.
  """
  paths = sorted(glob.glob(os.path.join(workdir, 'checkpoints', '*.pt')))
  if not paths:
    raise ValueError(f'{workdir} holds no checkpoints (checkpoints/*.pt); '
                     'give a workdir that python -m launch.run trained.')
  with open(os.path.join(workdir, 'config.json')) as f:
    time_limit = json.load(f).get('time_limit')
  rows = {}
  for path in paths:
    with open(os.path.join(workdir, 'runs', os.path.basename(path)[:-3]
                           + '.json')) as f:
      record = json.load(f)
    if methods and record['method'] not in methods:
      continue
    agent, payload = load_policy(path)
    # The episodes the runs were trained on (the task's own if unset).
    success, _ = evaluate(agent, payload['task_id'], episodes=episodes,
                          time_limit=time_limit)
    row = rows.setdefault((record['target'], record['method']),
                          {'seeds': [], 'success': []})
    row['seeds'] += list(payload['seeds'])
    row['success'] += [round(float(s), 4) for s in success]
  out = []
  for (target, method), row in sorted(rows.items()):
    ci = stats.stratified_bootstrap_ci(row['success'])
    out.append({'target': target, 'method': method, 'seeds': row['seeds'],
                'episodes': episodes, 'success': row['success'],
                'iqm': stats.iqm(row['success']), 'ci95': list(ci)})
  return out


def write(workdir, rows, episodes, command):
  """Writes `evaluation.json` and `evaluation.md` into `workdir`; returns
  the markdown's lines."""
  with atomic.atomic_open(os.path.join(workdir, 'evaluation.json'), 'w') as f:
    json.dump({'command': command, 'episodes': episodes, 'results': rows}, f,
              indent=1)
  lines = [f'# Deterministic evaluation of {workdir}', '',
           f'Each run\'s mean action on {episodes} fresh episodes.', '',
           '| target | method | runs | success IQM [95% CI] | per run |',
           '|---|---|---:|---|---|']
  for r in rows:
    lines.append(f'| {r["target"]} | {r["method"]} | {len(r["success"])} | '
                 f'{r["iqm"]:.2f} [{r["ci95"][0]:.2f}, {r["ci95"][1]:.2f}] | '
                 + ' '.join(f'{s:.2f}' for s in r['success']) + ' |')
  with atomic.atomic_open(os.path.join(workdir, 'evaluation.md'), 'w') as f:
    f.write('\n'.join(lines) + '\n')
  return lines

"""Deterministic evaluation of a sweep's trained policies.

    python -m launch.evaluate WORKDIR [--episodes=100] [--methods=ppo]

Loads every job checkpoint of WORKDIR (`checkpoints/<job>.pt`) and runs each
run's deterministic policy (the mean action) on fresh episodes of its
target, seeded apart from training and as long as the runs' own episodes
(`agents.evaluate`); every job's checkpoint restores into a PPO
(`agents.evaluate.load_policy`). Writes
`WORKDIR/evaluation.json` and `evaluation.md`: per target and method, each
run's success rate, their IQM and its 95% stratified-bootstrap interval.
This is how the transfer ladder's learnability witness is measured
(docs/ladder.md).
"""

import glob
import json
import os
import sys

from absl import app
from absl import flags

os.environ.setdefault('MUJOCO_GL', 'egl')

# pylint: disable=wrong-import-position
from agents.evaluate import evaluate  # noqa: E402
from agents.evaluate import load_policy  # noqa: E402
from hetero_suite import atomic  # noqa: E402
from launch.scoring import stats  # noqa: E402
# pylint: enable=wrong-import-position

_EPISODES = flags.DEFINE_integer('episodes', 100,
                                 'Evaluation episodes per run.')
_METHODS = flags.DEFINE_list('methods', None,
                             'Methods to evaluate; default: all.')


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


def main(argv):
  if len(argv) != 2:
    raise SystemExit('usage: python -m launch.evaluate WORKDIR '
                     '[--episodes=100] [--methods=ppo,...]')
  workdir = argv[1]
  try:
    rows = evaluate_workdir(workdir, _EPISODES.value, _METHODS.value)
  except (ValueError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  with atomic.atomic_open(os.path.join(workdir, 'evaluation.json'), 'w') as f:
    json.dump({'command': ' '.join(['python', '-m', 'launch.evaluate']
                                   + sys.argv[1:]), 'results': rows}, f,
              indent=1)
  lines = [f'# Deterministic evaluation of {workdir}', '',
           f'Each run\'s mean action on {_EPISODES.value} fresh episodes.', '',
           '| target | method | runs | success IQM [95% CI] | per run |',
           '|---|---|---:|---|---|']
  for r in rows:
    lines.append(f'| {r["target"]} | {r["method"]} | {len(r["success"])} | '
                 f'{r["iqm"]:.2f} [{r["ci95"][0]:.2f}, {r["ci95"][1]:.2f}] | '
                 + ' '.join(f'{s:.2f}' for s in r['success']) + ' |')
  with atomic.atomic_open(os.path.join(workdir, 'evaluation.md'), 'w') as f:
    f.write('\n'.join(lines) + '\n')
  print('\n'.join(lines))


if __name__ == '__main__':
  app.run(main)

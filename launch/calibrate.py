"""Calibrates the paper protocol's free settings on PPO alone.

    python -m launch.calibrate [--num_seeds=5] [--settings=base,no_norm_adv]

The paper leaves open observation normalisation, advantage standardisation,
whether the time limit is terminal, and the batch (M, epochs, minibatches).
Each setting below is run for PPO only, under the `paper` protocol, on the
eight targets of Tables III and IV (the experiments that
`baselines/paper_tables.json` names for each table); its fit is how far PPO's five-phase success, averaged over each
table's four tasks as the paper averages it (`compare.paper_table`), lies
from the paper's PPO rows. No transfer method is run or looked at, so the
choice cannot favour one. Success only: rewards are on this suite's own
scale (-d / 0.2 per step), not the paper's.

Writes `<out>/paper_protocol_ppo.json` and `.md` (every setting tried, with
its per-phase differences), resumable: each setting's sweeps live in
`<workdir>/<setting>/<experiment>`.
"""

import importlib
import json
import os

from absl import app
from absl import flags
import numpy as np

import baselines
from hetero_suite import atomic
from launch import compare
from launch import sweep

# name: PPO overrides on top of the paper protocol (one-step TD, eq. 7/15).
SETTINGS = {
    'base': {},
    'no_norm_adv': {'norm_adv': False},
    'no_norm_obs': {'norm_obs': False},
    'timeout_terminal': {'bootstrap_truncation': False},
    'no_norms': {'norm_obs': False, 'norm_adv': False},
    'no_norm_adv_timeout_terminal': {'norm_adv': False,
                                     'bootstrap_truncation': False},
    'epochs4': {'update_epochs': 4},
    'batch512': {'rollout_length': 64, 'num_minibatches': 2},
}
# {table: its experiments}, and every experiment once, in the tables' order.
TABLES = {name: tuple(t['experiments'])
          for name, t in baselines.paper_tables().items()}
EXPERIMENTS = tuple(dict.fromkeys(e for exps in TABLES.values() for e in exps))
GOAL = 0.08  # Every phase within +-0.08 of the paper's PPO row.

_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 5, 'Runs per target.')
_SETTINGS = flags.DEFINE_list('settings', list(SETTINGS), 'Settings to run.')
_WORKDIR = flags.DEFINE_string('workdir', 'workdir/calibration',
                               'Where the sweeps go.')
_OUT = flags.DEFINE_string('out', 'baselines/calibration', 'Where the '
                           'search is written.')


def setting_config(experiment, overrides, num_seeds):
  config = importlib.import_module(f'configs.{experiment}').get_config(
      'paper')
  config.methods = 'ppo'
  config.num_seeds = num_seeds
  for key, value in overrides.items():
    config.ppo[key] = value
  return config


def fit(results):
  """{table: {'success_diff': [5], 'max_abs': float}} of PPO's rows."""
  out = {}
  for table in TABLES:
    row = compare.paper_table(results, table)['ppo']['success']
    out[table] = {'ours': row['ours'], 'paper': row['paper'],
                  'diff': row['diff'],
                  'max_abs': float(np.max(np.abs(row['diff'])))}
  return out


def main(argv):
  del argv
  unknown = sorted(set(_SETTINGS.value) - set(SETTINGS))
  if unknown:
    raise SystemExit(f'error: unknown settings {unknown}; valid: '
                     f'{", ".join(SETTINGS)}.')
  search = []
  for name in _SETTINGS.value:
    results = []
    for experiment in EXPERIMENTS:
      workdir = os.path.join(_WORKDIR.value, name, experiment)
      config = setting_config(experiment, SETTINGS[name], _NUM_SEEDS.value)
      sweep.run(config, workdir, command=f'python -m launch.calibrate '
                f'--settings={name} --num_seeds={_NUM_SEEDS.value}')
      with open(os.path.join(workdir, 'report.json')) as f:
        results.extend(json.load(f)['results'])
    entry = {'setting': name, 'ppo_overrides': SETTINGS[name],
             'num_seeds': _NUM_SEEDS.value, 'fit': fit(results)}
    entry['within_goal'] = all(t['max_abs'] <= GOAL
                               for t in entry['fit'].values())
    search.append(entry)
    print(f'{name}: max |diff| III {entry["fit"]["III"]["max_abs"]:.2f}, '
          f'IV {entry["fit"]["IV"]["max_abs"]:.2f}', flush=True)
  os.makedirs(_OUT.value, exist_ok=True)
  with atomic.atomic_open(os.path.join(_OUT.value, 'paper_protocol_ppo.json'),
                          'w') as f:
    json.dump({'goal': GOAL, 'protocol': 'paper', 'search': search}, f,
              indent=1)
  lines = ['# PPO under the paper protocol: calibration search', '',
           f'PPO only, {_NUM_SEEDS.value} runs per target, 1000 episodes; '
           'success per phase (20..100%) averaged over each table\'s four '
           "tasks, minus the paper's PPO row. Goal: every |diff| <= "
           f'{GOAL}. Made by `python -m launch.calibrate`.', '',
           '| setting | PPO overrides | Table III diff | max | Table IV diff '
           '| max | within goal |', '|---|---|---|---:|---|---:|---|']
  for e in search:
    cells = []
    for table in TABLES:
      d = e['fit'][table]
      cells += [' '.join(f'{v:+.2f}' for v in d['diff']),
                f'{d["max_abs"]:.2f}']
    lines.append(f'| {e["setting"]} | {e["ppo_overrides"] or "-"} | '
                 + ' | '.join(cells) + f' | {e["within_goal"]} |')
  with atomic.atomic_open(os.path.join(_OUT.value, 'paper_protocol_ppo.md'),
                          'w') as f:
    f.write('\n'.join(lines) + '\n')
  print('\n'.join(lines))


if __name__ == '__main__':
  app.run(main)

"""Calibrates a protocol's free settings on PPO alone.

    python -m launch.calibrate [--protocol=paper] [--num_seeds=5]
        [--settings=base,no_norm_adv]

The paper leaves settings open: under the `paper` protocol observation
normalisation, advantage standardisation, whether the time limit is
terminal and the batch (M, epochs, minibatches); under the `authors`
protocol (the PTF authors' loop) what the episode budget counts, M and
observation normalisation. Each setting of a protocol's search
(`SEARCHES`) is run for PPO only on the eight targets of Tables III and IV
(the experiments that `baselines/paper_tables.json` names for each table);
its fit is how far PPO's five-phase success, averaged over each table's
four tasks as the paper averages it (`compare.paper_table`), lies from the
paper's PPO rows. No transfer method is run or looked at, so the choice
cannot favour one. Success only: rewards are on this suite's own scale
(-d / 0.2 per step), not the paper's.

Writes `<out>/<protocol>_protocol_ppo.json` and `.md` (every setting tried,
with its per-phase differences), resumable: each setting's sweeps live in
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
from launch.scoring import compare
from launch.sweep import driver as sweep

# {protocol: {setting: overrides}}; each override is a dotted config key
# (`ppo.norm_obs`, `budget_unit`) and its value, on top of the protocol.
SEARCHES = {
    # The paper protocol (one-step TD, eqs. 7/15) keeps CleanRL's loop.
    'paper': {
        'base': {},
        'no_norm_adv': {'ppo.norm_adv': False},
        'no_norm_obs': {'ppo.norm_obs': False},
        'timeout_terminal': {'ppo.bootstrap_truncation': False},
        'no_norms': {'ppo.norm_obs': False, 'ppo.norm_adv': False},
        'no_norm_adv_timeout_terminal': {'ppo.norm_adv': False,
                                         'ppo.bootstrap_truncation': False},
        'epochs4': {'ppo.update_epochs': 4},
        'batch512': {'ppo.rollout_length': 64, 'ppo.num_minibatches': 2},
    },
    # The authors' loop: what the budget counts, M, and observation
    # normalisation (the authors have none); M matters to an episode budget
    # only through how often a run updates, so it is searched where the
    # budget counts updates.
    'authors': {
        f'{unit}_m{m}_norm_obs_{"on" if norm else "off"}': {
            'budget_unit': unit, 'ppo.rollout_length': m,
            'ppo.norm_obs': norm}
        for unit, m in (('updates', 32), ('updates', 64), ('episodes', 32),
                        ('updates', 128))
        for norm in (False, True)},
}
SETTINGS = SEARCHES['paper']
# {table: its experiments}, and every experiment once, in the tables' order.
TABLES = {name: tuple(t['experiments'])
          for name, t in baselines.paper_tables().items()}
EXPERIMENTS = tuple(dict.fromkeys(e for exps in TABLES.values() for e in exps))
GOAL = 0.08  # Every phase within +-0.08 of the paper's PPO row.

_PROTOCOL = flags.DEFINE_enum('protocol', 'paper', list(SEARCHES),
                              'The protocol whose free settings are searched.')
_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 5, 'Runs per target.')
_SETTINGS = flags.DEFINE_list('settings', None, 'Settings to run (default: '
                              'all of the protocol\'s).')
_WORKDIR = flags.DEFINE_string('workdir', 'workdir/calibration',
                               'Where the sweeps go.')
_OUT = flags.DEFINE_string('out', 'baselines/calibration', 'Where the '
                           'search is written.')


def setting_config(experiment, overrides, num_seeds, protocol='paper'):
  """PPO alone on `experiment`'s targets under `protocol` and `overrides`."""
  config = importlib.import_module(f'configs.{experiment}').get_config(
      protocol)
  config.methods = 'ppo'
  config.num_seeds = num_seeds
  for key, value in overrides.items():
    *parents, last = key.split('.')
    node = config
    for part in parents:
      node = node[part]
    node[last] = value
  return config


def fit(results):
  """{table: {'ours', 'paper', 'diff': [5], 'max_abs'}} of PPO's success."""
  out = {}
  for table in TABLES:
    row = compare.paper_table(results, table)['ppo']['success']
    out[table] = {'ours': row['ours'], 'paper': row['paper'],
                  'diff': row['diff'],
                  'max_abs': float(np.max(np.abs(row['diff'])))}
  return out


def _markdown(protocol, search, num_seeds):
  lines = [f'# PPO under the {protocol} protocol: calibration search', '',
           f'PPO only, {num_seeds} runs per target, 1000 episodes (or '
           'updates, where the budget counts them); success per phase '
           "(20..100%) averaged over each table's four tasks, minus the "
           f"paper's PPO row. Goal: every |diff| <= {GOAL}. Made by "
           f'`python -m launch.calibrate --protocol={protocol}`.', '',
           '| setting | overrides | Table III diff | max | Table IV diff '
           '| max | within goal |', '|---|---|---|---:|---|---:|---|']
  for e in search:
    cells = []
    for table in TABLES:
      d = e['fit'][table]
      cells += [' '.join(f'{v:+.2f}' for v in d['diff']),
                f'{d["max_abs"]:.2f}']
    lines.append(f'| {e["setting"]} | {e["overrides"] or "-"} | '
                 + ' | '.join(cells) + f' | {e["within_goal"]} |')
  return '\n'.join(lines) + '\n'


def main(argv):
  del argv
  protocol = _PROTOCOL.value
  settings = SEARCHES[protocol]
  names = _SETTINGS.value or list(settings)
  unknown = sorted(set(names) - set(settings))
  if unknown:
    raise SystemExit(f'error: unknown settings {unknown}; valid: '
                     f'{", ".join(settings)}.')
  search = []
  for name in names:
    results = []
    for experiment in EXPERIMENTS:
      workdir = os.path.join(_WORKDIR.value, name, experiment)
      config = setting_config(experiment, settings[name], _NUM_SEEDS.value,
                              protocol)
      sweep.run(config, workdir, command=f'python -m launch.calibrate '
                f'--protocol={protocol} --settings={name} '
                f'--num_seeds={_NUM_SEEDS.value}')
      with open(os.path.join(workdir, 'report.json')) as f:
        results.extend(json.load(f)['results'])
    entry = {'setting': name, 'overrides': settings[name],
             'num_seeds': _NUM_SEEDS.value, 'fit': fit(results)}
    entry['within_goal'] = all(t['max_abs'] <= GOAL
                               for t in entry['fit'].values())
    search.append(entry)
    print(f'{name}: max |diff| III {entry["fit"]["III"]["max_abs"]:.2f}, '
          f'IV {entry["fit"]["IV"]["max_abs"]:.2f}', flush=True)
  os.makedirs(_OUT.value, exist_ok=True)
  stem = os.path.join(_OUT.value, f'{protocol}_protocol_ppo')
  with atomic.atomic_open(stem + '.json', 'w') as f:
    json.dump({'goal': GOAL, 'protocol': protocol, 'search': search}, f,
              indent=1)
  text = _markdown(protocol, search, _NUM_SEEDS.value)
  with atomic.atomic_open(stem + '.md', 'w') as f:
    f.write(text)
  print(text)


if __name__ == '__main__':
  app.run(main)

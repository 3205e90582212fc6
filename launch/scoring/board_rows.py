"""The board's rows and tiers: which inputs make a row, on which tier, and
why a row is not ranked (`launch.leaderboard`).

- A tier is its set of targets: the paper's eight (Tables III and IV) and
  the transfer ladder's four (`configs/ladder.py`); targets of neither form
  a tier of their own, named by the experiment that ran them.
- A row is one method (or the label `--names` gives an input); a method's
  entries from several inputs combine into one row. A row that mixes
  settings (protocols, budgets, or the inputs' recorded configs) is
  refused, not combined, and so is one off its tier's reference budget.
"""

import collections
import functools
import json
import os

import numpy as np

import baselines
from configs import protocols
from configs import tiers
from launch.scoring import names as names_lib
from launch.scoring import inputs as inputs_lib
from launch.scoring import results as results_lib
from launch.scoring import settings


PAPER_TIER = 'paper'


LADDER_TIER = 'ladder'


# What a reference budget is (the protocol is the board's own key).
BUDGET_KEYS = ('episodes', 'time_limit', 'budget_unit', 'num_seeds')


YOURS = ' (yours)'


def paper_targets():
  return tuple(t for table in baselines.paper_tables().values()
               for t in table['targets'])


@functools.lru_cache(maxsize=1)
def reference_tiers():
  """{tier: its targets}: the paper's eight and the ladder's four."""
  return {PAPER_TIER: paper_targets(),
          LADDER_TIER: tiers.LADDER_TARGETS}


def tier_of(target, experiment):
  """The reference tier holding `target`, else the experiment's own."""
  for tier, targets in reference_tiers().items():
    if target in targets:
      return tier
  return experiment


def entry_budget(entry):
  """{episodes, time_limit, budget_unit, num_seeds} of a result entry."""
  budget = {k: entry.get(k) for k in BUDGET_KEYS}
  budget['budget_unit'] = budget['budget_unit'] or 'episodes'
  return budget


@functools.lru_cache(maxsize=1)
def _reference_budgets():
  found = collections.defaultdict(collections.Counter)
  for name in inputs_lib.reference_names():
    path = os.path.join(baselines.SCORES_DIR, f'{name}.json')
    _, entries, _, _ = inputs_lib.load_input(path)
    for e in entries:
      tier = tier_of(e['target'], None)
      if tier:
        found[(tier, e.get('protocol'))][
            json.dumps(entry_budget(e), sort_keys=True)] += 1
  return {key: json.loads(c.most_common(1)[0][0]) for key, c in found.items()}


def reference_budget(tier, protocol):
  """The budget of the shipped references of `tier` under `protocol` (under
  the default protocol where that one has none); None off the tiers."""
  budgets = _reference_budgets()
  return budgets.get((tier, protocol)) or budgets.get(
      (tier, protocols.DEFAULT))


def describe(budget):
  return (f'{budget["num_seeds"]} runs of {budget["episodes"]} '
          f'{budget["budget_unit"]}, time limit {budget["time_limit"]} s')


def _budget_difference(budget, reference):
  return '; '.join(f'{k} {budget[k]} (the references: {reference[k]})'
                   for k in BUDGET_KEYS if budget[k] != reference[k])


def entry_command(tier, protocol, method):
  """The command that trains `method` on every target of a reference tier
  at its budget, or None off the reference tiers."""
  if tier not in reference_tiers():
    return None
  arg = tier if protocol in (None, protocols.DEFAULT) else f'{tier},{protocol}'
  base = method[:-len(YOURS)] if method.endswith(YOURS) else method
  # A network named by `@` is kept as the sweep's ppo.architecture: the
  # command trains the same row (`launch.scoring.names.command_flags`).
  flags_ = ' '.join(names_lib.command_flags(base))
  return (f'python -m launch.run --config=configs/tier.py:{arg} '
          f'{flags_} (with your own overrides)')


def input_settings(path):
  """The config keys that change a run's numbers, of a workdir (or of a
  report that records its `config`); None where none is recorded."""
  config = None
  if os.path.isdir(path):
    with open(os.path.join(path, 'config.json')) as f:
      config = json.load(f)
  elif path.endswith('.json'):
    with open(path) as f:
      config = json.load(f).get('config')
  if not config:
    return None
  # The experiment's name says where it came from, not how it ran.
  return {k: v for k, v in settings.result_config(config).items()
          if k != 'name'}


def _settings_difference(settings):
  """The top-level keys on which recorded settings differ, or None."""
  known = [s for s in settings if s is not None]
  keys = sorted({k for s in known for k in s
                 if len({json.dumps(t.get(k), sort_keys=True)
                         for t in known}) > 1})
  return ', '.join(keys) or None


class Row:
  """One row's entries, {target: entry}, and where they came from."""

  def __init__(self, name, method, yours):
    self.name, self.method, self.yours = name, method, yours
    self.entries, self.inputs, self.settings = {}, {}, []


def gather(inputs, names=None, reference=None):
  """{tier: {row name: Row}} of the inputs.

  Args:
    inputs: workdirs, report.json paths or `ref:NAME`s.
    names: a label per input that is not a reference, or None.
    reference: a bool per input, True for the shipped references (their
      rows keep the method's name); default: the `ref:` inputs.

  Raises:
    ValueError: for bad inputs, or two inputs giving one row the same
      target.
  """
  if reference is None:
    reference = [i.startswith(inputs_lib.REFERENCE_PREFIX) for i in inputs]
  paths = inputs_lib.resolve_inputs(inputs)
  own = [p for p, r in zip(paths, reference, strict=True) if not r]
  if names and len(names) != len(own):
    raise ValueError(f'--names gives {len(names)} names for {len(own)} '
                     'inputs that are not references.')
  labels = iter(names or [None] * len(own))
  tiers = collections.defaultdict(dict)
  for path, ref in zip(paths, reference, strict=True):
    label = None if ref else next(labels)
    experiment, entries, _, _ = inputs_lib.load_input(path)
    settings = None if ref else input_settings(path)
    methods = sorted({e['method'] for e in entries})
    for e in entries:
      if ref or not names:
        name = e['method']
      else:
        name = label if len(methods) == 1 else f'{label}/{e["method"]}'
      tier = tier_of(e['target'], experiment)
      row = tiers[tier].setdefault((name, not ref),
                                   Row(name, e['method'], not ref))
      if e['target'] in row.entries:
        raise ValueError(
            f'{name} on {e["target"]} comes from two inputs '
            f'({row.inputs[e["target"]]} and {path}); give --names to tell '
            'them apart.')
      row.entries[e['target']] = e
      row.inputs[e['target']] = path
      row.settings.append(settings)
  out = {}
  for tier, rows in tiers.items():
    taken = {name for name, yours in rows if not yours}
    out[tier] = {}
    for (name, yours), row in rows.items():
      if yours and name in taken:
        row.name = name + YOURS
      out[tier][row.name] = row
  return out


def seeds_of(row, targets):
  return [results_lib.entry_seeds(row.entries[t]) for t in targets]


def refusal(row, targets, budget, budget_check):
  """Why `row` is not ranked on a tier of `targets`, or None."""
  missing = [t for t in targets if t not in row.entries]
  if missing:
    return (f'on {len(targets) - len(missing)} of {len(targets)} targets '
            f'(missing {", ".join(missing)})')
  entries = [row.entries[t] for t in targets]
  # Every metric (`launch.scoring.metrics`) reads all five phases of every
  # run: an entry without them is refused, naming the file it came from.
  for t in targets:
    per_run = row.entries[t].get('phases', {}).get('success_per_run')
    if per_run is None:
      return (f'{row.inputs[t]} has no per-run phases for {t} (a report '
              'made before they were kept): rerun launch.report on its '
              'workdir, or enter the workdir itself')
    phases = np.asarray(per_run, dtype=np.float64)
    if (phases.ndim != 2 or phases.shape[1] != results_lib.NUM_PHASES
        or not np.isfinite(phases).all()):
      return (f'{row.inputs[t]} has no score in some of the '
              f'{results_lib.NUM_PHASES} phases for {t} (fewer episodes '
              'than phases)')
  protocols_seen = sorted({str(e.get('protocol')) for e in entries})
  if len(protocols_seen) > 1:
    return f'mixes protocols ({", ".join(protocols_seen)}) across targets'
  budgets = {json.dumps(entry_budget(e), sort_keys=True) for e in entries}
  if len(budgets) > 1:
    return ('mixes budgets across targets ('
            + ' vs '.join(describe(json.loads(b)) for b in sorted(budgets))
            + ')')
  differs = _settings_difference(row.settings)
  if differs:
    return f'mixes settings across its inputs ({differs} differ)'
  if budget_check and budget is not None:
    differs = _budget_difference(entry_budget(entries[0]), budget)
    if differs:
      return f'not at the reference budget: {differs}'
  return None


def reference_inputs():
  """The `ref:` names of both tiers' shipped references (short names:
  the protocol of the first workdir given, else the default one)."""
  experiments = dict.fromkeys(e for t in baselines.paper_tables().values()
                              for e in t['experiments'])
  inputs = [f'ref:{e}' for e in experiments]
  if LADDER_TIER in set(inputs_lib.reference_names()):
    inputs.append(f'ref:{LADDER_TIER}')
  return inputs

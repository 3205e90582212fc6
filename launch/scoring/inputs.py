"""A report's inputs: a sweep's workdir, a `report.json`, or a shipped
reference report named `ref:NAME` (resolved in the installed package, so
that it works from any folder; `python -m launch.report --references`
lists them), read as results (`launch.scoring.results`).
"""

import glob
import json
import os

import numpy as np

import baselines
from configs import protocols
from launch.scoring import results as results_lib


REFERENCE_PREFIX = 'ref:'


def reference_names():
  """The shipped reference reports, as `ref:` names (`paper_protocol/insert4`)."""
  paths = glob.glob(os.path.join(baselines.SCORES_DIR, '**', '*.json'),
                    recursive=True)
  return sorted(os.path.relpath(p, baselines.SCORES_DIR)[:-len('.json')]
                for p in paths)


def reference_path(name, protocol=None):
  """The file of the shipped reference report `name`.

  `name` is a path under `baselines/scores/` without `.json`
  (`paper_protocol/insert4`, `ladder`), or a short name that the
  `protocol`'s reports are tried under first (`insert4`: under the paper
  protocol `paper_protocol/insert4`; `ladder`: under GAE `ladder_gae`).

  Raises:
    ValueError: naming the valid names.
  """
  protocol = protocol or protocols.DEFAULT
  first = {'paper': f'paper_protocol/{name}', 'gae': f'{name}_gae'}
  for candidate in (first.get(protocol), name):
    path = os.path.join(baselines.SCORES_DIR, f'{candidate}.json')
    if candidate and os.path.isfile(path):
      return path
  raise ValueError(f'No reference scores {REFERENCE_PREFIX}{name}; valid: '
                   + ', '.join(REFERENCE_PREFIX + n for n in reference_names())
                   + '.')


def workdir_protocol(path):
  """The protocol a workdir was made under, or None for anything else."""
  config_path = os.path.join(path, 'config.json')
  if not os.path.isfile(config_path):
    return None
  with open(config_path) as f:
    # A workdir made before protocols were recorded ran GAE.
    return json.load(f).get('protocol', 'gae')


def resolve_inputs(inputs):
  """The inputs with every `ref:NAME` replaced by its file.

  A short name is resolved under the protocol of the first input that is a
  workdir (the default protocol where none is).

  Raises:
    ValueError: for an unknown name, or an input that is neither a
      directory nor a file.
  """
  protocol = next((p for p in map(workdir_protocol, inputs) if p), None)
  out = []
  for path in inputs:
    if path.startswith(REFERENCE_PREFIX):
      path = reference_path(path[len(REFERENCE_PREFIX):], protocol)
    elif not (os.path.isdir(path) or os.path.isfile(path)):
      raise ValueError(f'{path} is neither a workdir nor a report.json (nor '
                       f'a reference {REFERENCE_PREFIX}NAME; python -m '
                       'launch.report --references lists them).')
    out.append(path)
  return out


def load_input(path):
  """(experiment name, results, curves, selection) of one input.

  `curves` is {target: {method: (reward [R, 20], success [R, 20])}}, each
  run's mean in every 5% of its budget (`entry_curves`; none for an entry
  made before curves were kept), and `selection` {(target, method):
  (sources, shares [E, S])}: per learning episode from a workdir's
  records; from a report.json the shares per phase, each held over its
  fifth of the episodes.

  Raises:
    ValueError: one line, for a path that is neither a workdir with
      finished runs nor a report.json.
  """
  if os.path.isdir(path):
    config_path = os.path.join(path, 'config.json')
    if not os.path.isfile(config_path):
      raise ValueError(f'{path} is not a workdir (no config.json; a '
                       'workdir is what python -m launch.run writes).')
    with open(config_path) as f:
      config = json.load(f)
    groups = results_lib.load_records(path)
    if not groups:
      raise ValueError(f'workdir {path} holds no finished runs yet (no '
                       'runs/*.json); run or resume its sweep first.')
    selection = {}
    for (target, method), g in groups.items():
      if results_lib.selection_shares(g['records'], g['sources'], g['episodes']):
        selection[(target, method)] = (g['sources'], results_lib.per_episode_selection(g))
    results = results_lib.build_results(groups, time_limit=config.get('time_limit'),
                            protocol=config.get('protocol', 'gae'),
                            budget_unit=config.get('budget_unit', 'episodes'))
    return config.get('name', path), results, entry_curves(results), selection
  try:
    with open(path) as f:
      data = json.load(f)
    results = list(data['results'])
    name = data['experiment']
  except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
    raise ValueError(f'{path} is neither a workdir nor a report.json (a '
                     'report.json has "experiment" and "results").'
                     ) from None
  selection = {}
  for r in results:
    if r.get('selection'):
      shares = np.array(list(r['selection'].values())).T  # [5, S]
      selection[(r['target'], r['method'])] = (
          list(r['selection']), np.repeat(shares, max(1, r['episodes'])
                                          // results_lib.NUM_PHASES, axis=0))
  return name, results, entry_curves(results), selection


def entry_curves(results):
  """{target: {method: (reward [R, 20], success [R, 20])}}: the entries'
  20-point curves (`results.curve`), for those that hold one."""
  curves = {}
  for r in results:
    if r.get('curve'):
      curves.setdefault(r['target'], {})[r['method']] = (
          np.asarray(r['curve']['reward'], dtype=np.float64),
          np.asarray(r['curve']['success'], dtype=np.float64))
  return curves


def labels(inputs, names=None):
  """A label per input: `names`, or the shortest unique tail of each path
  (`kickstart` for `workdir/kickstart`, `reacher3` for a reference file).

  Raises:
    ValueError: for a wrong number of names, or labels that are not unique.
  """
  if names:
    if len(names) != len(inputs):
      raise ValueError(f'--names gives {len(names)} names for {len(inputs)} '
                       'inputs.')
    out = list(names)
  else:
    parts = []
    for p in inputs:
      p = os.path.normpath(p)
      p = p[:-len('.json')] if p.endswith('.json') else p
      parts.append(p.split(os.sep))
    depth = 1
    while True:
      out = ['/'.join(q[-depth:]) for q in parts]
      if len(set(out)) == len(out) or depth >= max(map(len, parts)):
        break
      depth += 1
  if len(set(out)) != len(out):
    raise ValueError(f'Inputs need distinct labels, got {out}; give '
                     '--names.')
  return out


def load_sweeps(path):
  """The launches that trained a workdir's runs (`sweeps.jsonl`), or []."""
  path = os.path.join(path, 'sweeps.jsonl')
  if not os.path.isfile(path):
    return []
  with open(path) as f:
    return [json.loads(line) for line in f if line.strip()]

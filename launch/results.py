"""What a report is made of: a sweep's records, or a report.json, as results.

An input is a sweep's workdir, a `report.json`, or a shipped reference
report named `ref:NAME` (resolved in the installed package, so that it
works from any folder; `python -m launch.report --references` lists them).
A result entry is one (target, method): its five phases of averaged reward
and success (the paper's Tables III/IV), each run's phase success, the
final-phase IQM with its 95% interval, and the source selection shares.
"""

import collections
import glob
import json
import os

import numpy as np

import baselines
from configs import protocols
from hetero_suite import goals
from launch import stats

NUM_PHASES = 5
REFERENCE_PREFIX = 'ref:'


def load_records(workdir):
  """Groups a workdir's job records by (target, method), seeds in order."""
  groups = collections.defaultdict(list)
  for path in sorted(glob.glob(os.path.join(workdir, 'runs', '*.json'))):
    with open(path) as f:
      record = json.load(f)
    groups[(record['target'], record['method'])].append(record)
  merged = {}
  for key, records in groups.items():
    records.sort(key=lambda r: r['seeds'][0])
    merged[key] = {
        'seeds': sum((r['seeds'] for r in records), []),
        'returns': np.concatenate([np.asarray(r['returns']) for r in records]),
        'success': np.concatenate([np.asarray(r['success']) for r in records]),
        'env_steps': sum(sum(r['env_steps']) for r in records),
        'episodes': records[0]['episodes'],
        'sources': records[0].get('sources', []),
        'records': records,
    }
  return merged


def phase_means(x):
  """Means over runs and episodes in five equal phases of training: [5]."""
  return [float(np.mean(p)) if p.size else float('nan')
          for p in np.array_split(x, NUM_PHASES, axis=1)]


def run_phase_means(x):
  """Each run's mean in each of the five phases: [runs, 5]; NaN in a phase
  with no episodes (a budget under five episodes), without numpy's
  empty-slice warnings."""
  return np.stack([p.mean(1) if p.shape[1] else np.full(len(p), np.nan)
                   for p in np.array_split(x, NUM_PHASES, axis=1)], 1)


def selection_counts(records, num_sources, episodes, bins):
  """Counts [bins, S] of source choices, binned by the episode of each update.

  `bins` = NUM_PHASES bins the phases; `bins` = episodes bins per episode.
  """
  counts = np.zeros((bins, num_sources))
  for record in records:
    selection = record['updates'].get('selection') or []
    done = record['updates']['episodes_done'][:len(selection)]
    for sel, ep in zip(selection, done, strict=True):
      for run_counts, e in zip(sel, ep, strict=True):
        counts[min(bins - 1, e * bins // max(episodes, 1))] += run_counts
  return counts


def selection_shares(records, sources, episodes):
  """{source: [share in each phase]} of the runs' source choices.

  Returns None when no update chose a source (not a transfer method).
  """
  counts = selection_counts(records, len(sources), episodes, NUM_PHASES)
  if not counts.any():
    return None
  shares = counts / np.maximum(counts.sum(1, keepdims=True), 1)
  return {src: shares[:, i].round(4).tolist()
          for i, src in enumerate(sources)}


def per_episode_selection(group):
  """Shares [E, S] of source choices per learning episode, over runs."""
  episodes = group['episodes']
  counts = selection_counts(group['records'], len(group['sources']), episodes,
                            episodes)
  # Carry the last choice forward over episodes without an update.
  for e in range(1, episodes):
    if not counts[e].any():
      counts[e] = counts[e - 1]
  return counts / np.maximum(counts.sum(1, keepdims=True), 1)


def right_sources(target, sources):
  """The sources on the goal nearest the target's (the paper's right ones:
  G1 for g, G1 and G4 for g'); () where a goal is not a fixed one."""
  goal = target.split('/')[-1]
  by_goal = collections.defaultdict(list)
  for s in sources:
    by_goal[s.split('/')[-1]].append(s)
  try:
    nearest = goals.nearest(goal, list(by_goal))
  except ValueError:
    return ()
  return tuple(s for g in nearest for s in by_goal[g])


def build_results(groups, time_limit=None, protocol=None,
                  budget_unit='episodes'):
  """The `results` entries of report.json, one per (target, method).

  `episodes` is the budget in `budget_unit` ('episodes', or 'updates':
  then every "episode" of the phases and curves is an update's entry,
  `agents.loop.train`)."""
  results = []
  for (target, method), g in sorted(groups.items()):
    per_run = run_phase_means(g['success'])
    final = per_run[:, -1]
    entry = {
        'target': target,
        'method': method,
        'num_seeds': len(g['seeds']),
        'episodes': g['episodes'],
        'time_limit': time_limit,
        'protocol': protocol,
        'budget_unit': budget_unit,
        'env_steps': int(g['env_steps']),
        # How the runs were batched into jobs: a run's numbers are the same
        # alone or batched only up to float32 rounding of batched matmuls,
        # so a bit-for-bit rerun (`launch.reproduce`) batches them alike.
        'job_seeds': [list(r['seeds']) for r in g['records']],
        'phases': {'reward': phase_means(g['returns']),
                   'success': phase_means(g['success']),
                   # Each run's mean success in each phase, [runs][5].
                   'success_per_run': per_run.round(6).tolist()},
        'final_success': {
            'iqm': stats.iqm(final),
            'ci95': list(stats.stratified_bootstrap_ci(final)),
            'per_run': np.round(final, 6).tolist(),  # Seeds in order.
        },
        'selection': selection_shares(g['records'], g['sources'],
                                      g['episodes']),
        # Provenance: the jobs' own training time, and the code and command
        # of their records.
        'wall_seconds': round(sum(r.get('wall_seconds', 0.0)
                                  for r in g['records']), 1),
        'commits': sorted({r['commit'] for r in g['records']
                           if r.get('commit')}),
        'commands': sorted({r['command'] for r in g['records']
                            if r.get('command')}),
        # The distinct machines its jobs ran on (`launch.machine`; null for
        # a record made before they were recorded): a rerun reproduces bit
        # for bit only on the same CPU capability and versions.
        'machines': [json.loads(m) for m in sorted({
            json.dumps(r.get('machine'), sort_keys=True)
            for r in g['records']})],
        # The source models its jobs read (by SHA-256; none for PPO): what
        # a transfer method's numbers came from.
        'source_sha256': _file_hashes(g['records'], 'source_sha256'),
    }
    pretrained = _file_hashes(g['records'], 'pretrained_sha256')
    if pretrained:  # The modular family's pretrained network, by SHA-256.
      entry['pretrained_sha256'] = pretrained
    results.append(entry)
  return results


def _file_hashes(records, key):
  """The {file: SHA-256} maps under `key` of all `records`, merged and
  sorted by file."""
  return dict(sorted((k, v) for r in records
                     for k, v in (r.get(key) or {}).items()))


def entry_seeds(entry):
  """The seeds of an entry's runs, in the order of its per-run scores.

  From `job_seeds` (jobs in the order of their first seed, as
  `load_records` merges them); an entry made before they were recorded ran
  seeds 0..num_seeds-1.
  """
  jobs = entry.get('job_seeds')
  if not jobs:
    return list(range(entry['num_seeds']))
  return [s for job in sorted(jobs, key=lambda j: j[0]) for s in job]


def phase_scores(entry, phase):
  """Per-run success in `phase` (0-4); None for a report without them."""
  if phase == NUM_PHASES - 1 and 'per_run' in entry['final_success']:
    return entry['final_success']['per_run']
  per_run = entry['phases'].get('success_per_run')
  return None if per_run is None else [run[phase] for run in per_run]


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

  `curves` is {target: {method: (returns [R, E], success [R, E])}} and
  `selection` {(target, method): (sources, shares [E, S])}: per learning
  episode from a workdir's records; from a report.json, no curves and the
  shares per phase, each held over its fifth of the episodes.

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
    groups = load_records(path)
    if not groups:
      raise ValueError(f'workdir {path} holds no finished runs yet (no '
                       'runs/*.json); run or resume its sweep first.')
    curves, selection = {}, {}
    for (target, method), g in groups.items():
      curves.setdefault(target, {})[method] = (g['returns'], g['success'])
      if selection_shares(g['records'], g['sources'], g['episodes']):
        selection[(target, method)] = (g['sources'], per_episode_selection(g))
    results = build_results(groups, time_limit=config.get('time_limit'),
                            protocol=config.get('protocol', 'gae'),
                            budget_unit=config.get('budget_unit', 'episodes'))
    return config.get('name', path), results, curves, selection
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
                                          // NUM_PHASES, axis=0))
  return name, results, {}, selection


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

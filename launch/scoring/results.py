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

from hetero_suite import goals
from launch.scoring import stats

NUM_PHASES = 5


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
    # Where each episode began, for the curves (`curve`): only where every
    # record holds it for every episode (-1 marks an episode of a loop
    # resumed from a state saved before it was kept).
    if all('starts' in r and min(map(min, r['starts'])) >= 0
           for r in records):
      for name in ('starts', 'envs', 'lengths'):
        merged[key][name] = np.concatenate(
            [np.asarray(r[name]) for r in records])
  return merged


CURVE_POINTS = 20  # Each run's success in every 5% of its budget.


def complete(starts, envs, lengths):
  """[E] mask of one run's episodes that began before the budget cut off
  any of its envs' episodes: `starts`, `envs`, `lengths` [E].

  The run stops when its budget of episodes has ended, with an episode in
  flight in each env; env e's began where its last recorded one ended. An
  episode that began after the earliest of those was recorded only if it
  was quick, a success more often than not, so a curve ordered by start
  would end too high: it ends at that earliest cut instead, before which
  every episode of every env was recorded. (An env that recorded no
  episode is not seen, and not counted.)"""
  ends = np.asarray(starts) + np.asarray(lengths)  # Each env's next start.
  envs = np.asarray(envs)
  cut = min(ends[envs == e].max() for e in np.unique(envs))
  return np.asarray(starts) < cut


def curve(x, starts=None, envs=None, lengths=None, points=CURVE_POINTS):
  """Each run's mean of `x` [R, E] in `points` equal parts of its
  episodes: [R, min(points, the fewest episodes a run keeps)] (fewer
  episodes than `points` give one point an episode, so that no part is
  empty).

  With `starts`, `envs` and `lengths` [R, E] (where each episode began,
  in which env, and how long it ran) a run's episodes are ordered by the
  loop step at which they began, then by env, as each env's k-th episode
  follows its (k-1)-th, and those that began after the budget cut off an
  env's episode are left out (`complete`; all kept without `lengths`). The log's own order is that
  in which episodes *end*: with 8 envs a run's first episodes to end are
  its quick ones, its successes, so a curve in that order starts too
  high. Without `starts` (records made before they were kept) the log's
  order, all episodes.
  """
  x = np.asarray(x, dtype=np.float64)
  if starts is None:
    runs = list(x)
  else:
    runs = []
    for xr, s, e, n in zip(x, np.asarray(starts), np.asarray(envs),
                           [None] * len(x) if lengths is None
                           else np.asarray(lengths), strict=True):
      keep = np.ones(len(s), bool) if n is None else complete(s, e, n)
      # lexsort sorts by its last key first; stable, so entries of one
      # episode (the updates budget unit) keep their order.
      order = np.lexsort((e[keep], s[keep]))
      runs.append(xr[keep][order])
  parts = max(1, min(points, min(len(r) for r in runs)))
  return np.array([[p.mean() for p in np.array_split(r, parts)]
                   for r in runs])


def _curves(g):
  """A group's `curve` entry: each run's success and reward curves."""
  where = [g.get(k) for k in ('starts', 'envs', 'lengths')]
  success = curve(g['success'], *where)
  return {'points': success.shape[1],
          'order': 'start' if where[0] is not None else 'end',
          'success': success.round(6).tolist(),
          'reward': curve(g['returns'], *where).round(4).tolist()}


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
        # Each run's success and reward in every 5% of its budget, ordered
        # by the episodes' starts (`curve`); 'end' where the records predate
        # `starts`. The board keeps reading the five phases, so that
        # references and new entries are read at one resolution.
        'curve': _curves(g),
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
        # The distinct machines its jobs ran on (`launch.sweep.machine`; null for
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



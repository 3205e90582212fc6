"""The board's statistics: each tier's rows ranked by aggregate IQM, their
groups, paired differences, probability of improvement, profiles and cost
(`launch.leaderboard` writes and draws them).
"""

import collections
import functools
import json
import os

import numpy as np

import baselines
from launch.scoring import board_rows
from launch.scoring import improvement as improvement_lib
from launch.scoring import names as names_lib
from launch.scoring import stats



THRESHOLDS = np.linspace(0.0, 1.0, 21)


# What a row costs (`python -m benchmarks.cost`): per tier, each method's
# time per 1,000 env steps as a ratio to MLP PPO, measured in one run.
COST_PATH = os.path.join(os.path.dirname(os.path.abspath(baselines.__file__)),
                         'cost', 'cost.json')


def _pairs(a, b, targets):
  """Whether rows a and b have run k under one seed on every target."""
  return board_rows.seeds_of(a, targets) == board_rows.seeds_of(b, targets)


def _difference(a, b, scores, seeds, reps):
  """(aggregate IQM of a minus b with its interval, paired): the paired
  bootstrap where the two rows' runs share seeds on every target, else
  the unpaired one."""
  paired = seeds[a] == seeds[b]
  diff = stats.aggregate_iqm_difference(
      scores[a], scores[b], paired=paired, reps=reps,
      seeds=(seeds[a], seeds[b]) if paired else None)
  return diff, paired


def assign_groups(rows, scores, seeds, reps=stats.REPS):
  """Groups down a ranking by paired differences from each group's leader.

  A row with fewer than `stats.MIN_RUNS` runs on some target (reachable
  with `--nobudget_check`) is ungrouped: its interval says nothing (one
  run a target collapses it to a point), so it neither joins nor opens a
  group; its `group` is None and `ungrouped` says why.

  Args:
    rows: the ranked rows (dicts, best first); each gets `group`,
      `vs_leader` ([difference, lo, hi] of the group leader's aggregate IQM
      minus its own; None for a leader) and `paired`.
    scores: {row method: one [runs] array per target}.
    seeds: {row method: one [runs] list of seeds per target}.

  Returns:
    The number of groups.
  """
  group, leader = 0, None
  for row in rows:
    name = row['method']
    fewest = min(len(np.atleast_1d(s)) for s in scores[name])
    if fewest < stats.MIN_RUNS:
      row.update(group=None, vs_leader=None, paired=None,
                 ungrouped=f'{fewest} run(s) on a target, fewer than the '
                 f'{stats.MIN_RUNS} an interval takes')
      continue
    if leader is None:
      group, leader = 1, name
      row.update(group=1, vs_leader=None, paired=None)
      continue
    diff, paired = _difference(leader, name, scores, seeds, reps)
    if diff[1] > 0 or diff[2] < 0:  # The interval excludes 0.
      group, leader = group + 1, name
    row.update(group=group, vs_leader=list(diff), paired=paired)
  return group


def same_network(rows, scores, seeds, reps=stats.REPS):
  """Each row's aggregate-IQM difference from PPO on its own network.

  Every ranked row gets `vs_same_network`: {reference, difference [d, lo,
  hi] (the row minus PPO on its network, `launch.scoring.names.same_network_ppo`:
  `ppo` for an MLP row, `ppo_smp` for `apgt_a0.5@smp`), paired}; None for
  that PPO itself, or where that PPO is not ranked on the board.

  Args:
    rows: the ranked rows (dicts, with `method` and `base_method`).
    scores, seeds: as `assign_groups`'.
  """
  for row in rows:
    ppo = names_lib.same_network_ppo(row['base_method'])
    if ppo == row['method'] or ppo not in scores:
      row['vs_same_network'] = None
      continue
    diff, paired = _difference(row['method'], ppo, scores, seeds, reps)
    row['vs_same_network'] = {'reference': ppo, 'difference': list(diff),
                              'paired': paired}


@functools.lru_cache(maxsize=4)
def _costs(path):
  if not os.path.exists(path):
    return {}
  with open(path) as f:
    return json.load(f).get('tiers', {})


def cost_ratio(tier, method, path=None):
  """`method`'s cost per env step on `tier` as a ratio to MLP PPO, from
  `benchmarks.cost`'s measurement (`COST_PATH`); None where it has none.
  A row of yours is not measured: its cost is yours to measure."""
  entry = _costs(path or COST_PATH).get(tier, {}).get(method)
  return entry['ratio'] if entry else None


def pareto_front(points):
  """The indices of (cost, success) `points` that no other point beats:
  none is as cheap or cheaper with at least the same success, and better
  in one. Cheapest first."""
  order = sorted(range(len(points)), key=lambda k: (points[k][0],
                                                    -points[k][1]))
  front, best = [], -np.inf
  for k in order:
    if points[k][1] > best:
      front.append(k)
      best = points[k][1]
  return front


def improvement_matrix(final, order, reps=stats.REPS):
  """{x: {y: [P(x > y), lo, hi]}} of final success, for x != y
  (`launch.scoring.improvement.improvement_matrix`)."""
  return improvement_lib.improvement_matrix(final, order, reps=reps)


def _board(tier, protocol, rows, targets, budget_check, reps):
  """One board: its ranked rows, groups, matrices and refusals."""
  budget = board_rows.reference_budget(tier, protocol)
  if budget is None:  # Off the reference tiers: its complete rows' budget.
    seen = collections.Counter(
        json.dumps(board_rows.entry_budget(r.entries[targets[0]]), sort_keys=True)
        for r in rows if all(t in r.entries for t in targets))
    budget = json.loads(seen.most_common(1)[0][0]) if seen else None
  ranked, unranked = [], {}
  for row in rows:
    why = board_rows.refusal(row, targets, budget, budget_check)
    if why:
      command = board_rows.entry_command(tier, protocol, row.method)
      unranked[row.name] = {'why': why, 'yours': row.yours,
                            'command': command}
    else:
      ranked.append(row)
  table, scores, seeds = [], {}, {}
  for row in ranked:
    entry = {'method': row.name, 'yours': row.yours,
             'base_method': row.method,
             'network': names_lib.network_of(row.method),
             'targets': len(targets),
             'runs': int(sum(row.entries[t]['num_seeds'] for t in targets))}
    for name, phase in board_rows.PHASES.items():
      entry[name] = list(stats.aggregate_iqm(board_rows.scores_of(row, targets, phase),
                                             reps=reps))
    table.append(entry)
    scores[row.name] = board_rows.scores_of(row, targets, board_rows.PHASES['final'])
    seeds[row.name] = board_rows.seeds_of(row, targets)
  table.sort(key=lambda r: -r['final'][0])
  groups = assign_groups(table, scores, seeds, reps=reps)
  order = [r['method'] for r in table]
  improvement = improvement_matrix(scores, order, reps=reps)
  same_network(table, scores, seeds, reps=reps)
  for r in table:
    r['p_vs_ppo'] = improvement[r['method']].get('ppo')
    r['cost'] = None if r['yours'] else cost_ratio(tier, r['method'])
  bands = {m: improvement_lib.performance_profile_band(scores[m], THRESHOLDS, reps=reps)
           for m in order}
  return {
      'tier': tier, 'protocol': protocol, 'targets': list(targets),
      'budget': budget, 'budget_check': budget_check, 'reps': reps,
      'rows': table, 'unranked': unranked, 'groups': groups,
      'improvement': improvement,
      'profiles': {m: improvement_lib.performance_profile(scores[m], THRESHOLDS
                                                ).round(4).tolist()
                   for m in order},
      'profile_bands': {m: [b.round(4).tolist() for b in bands[m]]
                        for m in order},
      'thresholds': THRESHOLDS.round(4).tolist()}


def build(inputs, names=None, reference=None, budget_check=True,
          reps=stats.REPS):
  """The leaderboard's data: one board per (tier, protocol).

  Raises:
    ValueError: for bad inputs, or no row ranked on any tier.
  """
  boards = []
  order = list(board_rows.reference_tiers())  # The paper's tier first, then the rest.
  tiers = board_rows.gather(inputs, names, reference)
  for tier in sorted(tiers, key=lambda t: (order.index(t) if t in order
                                           else len(order), t)):
    rows = tiers[tier]
    targets = board_rows.reference_tiers().get(tier) or tuple(sorted(
        {t for r in rows.values() for t in r.entries}))
    by_protocol = collections.defaultdict(list)
    for row in rows.values():
      seen = collections.Counter(str(e.get('protocol'))
                                 for e in row.entries.values())
      by_protocol[seen.most_common(1)[0][0]].append(row)
    for protocol, members in sorted(by_protocol.items()):
      boards.append(_board(tier, protocol, members, targets, budget_check,
                           reps))
  if not any(b['rows'] for b in boards):
    first = next(((m, u) for b in boards for m, u in b['unranked'].items()),
                 None)
    hint = f' ({first[0]}: {first[1]["why"]})' if first else ''
    raise ValueError('No row is ranked on any tier' + hint + '; a tier needs '
                     'every one of its targets at its reference budget '
                     '(python -m launch.run --config=configs/tier.py:paper '
                     'trains one).')
  return boards

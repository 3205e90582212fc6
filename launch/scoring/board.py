"""The board's statistics: each tier's rows ranked by the aggregate IQM of
one metric (`metrics.RANK_BY`: the area under the success curve by
default), with every metric of `launch.scoring.metrics` beside it, their
groups, paired differences from PPO on the same network, probability of
improvement, profiles and cost (`launch.leaderboard` writes and draws
them).
"""

import collections
import functools
import json
import os

import numpy as np

import baselines
from configs import tiers
from launch.scoring import board_rows
from launch.scoring import improvement as improvement_lib
from launch.scoring import metrics as metrics_lib
from launch.scoring import names as names_lib
from launch.scoring import results as results_lib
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


# The curves figure (`board_plots.plot_curves`): the first rows of each
# tier, then PPO on each network and your rows.
TOP_CURVES = 5


def curve_rows(rows):
  """The ranked `rows` whose learning curves the board draws, with
  intervals: the first `TOP_CURVES`, PPO on the MLP and on each network
  over the links (not the MLP's controls, `ppo@mlp_*`), and every row of
  yours."""
  ppos = {names_lib.with_network('ppo', n)
          for n in (names_lib.DEFAULT_NETWORK,) + names_lib.MODULAR_NETWORKS}
  return rows[:TOP_CURVES] + [r for r in rows[TOP_CURVES:]
                              if r['yours'] or r['method'] in ppos]


def _oriented(metric, by_task):
  """`by_task` with higher-is-better: time to threshold negated, so that
  P(X > Y) and the profiles read "sooner" as better."""
  if metric in metrics_lib.LOWER_IS_BETTER:
    return [-np.asarray(s) for s in by_task]
  return by_task


def _metric_scores(row, targets, threshold):
  """({metric: one [runs] array per target}, [runs, 5] phases per target)."""
  phases = [metrics_lib.phase_matrix(row.entries[t]) for t in targets]
  per_target = [metrics_lib.per_run(p, threshold,
                                    results_lib.phase_scores(row.entries[t], 4))
                for p, t in zip(phases, targets, strict=True)]
  return {m: [s[m] for s in per_target] for m in metrics_lib.METRICS}, phases


def same_network(table, scores, seeds, rank_by, reps=stats.REPS):
  """Each row's difference from PPO on its own network in every metric,
  and its transfer ratio and forward transfer against it.

  Every ranked row gets `vs_same_network`: {reference, metrics {metric:
  [d, lo, hi]} (the row minus PPO on its network,
  `launch.scoring.names.same_network_ppo`: `ppo` for an MLP row, `ppo_smp`
  for `apgt_a0.5@smp`), difference (that of `rank_by`), paired}; None for
  that PPO itself, or where that PPO is not ranked on the board; with
  `too_few` (and no numbers) where either has fewer than `stats.MIN_RUNS`
  runs on a target. And `transfer_ratio`, `forward_transfer`
  (`metrics.ratios`: [1, 1, 1] and [0, 0, 0] for that PPO itself; None
  where it is not ranked, or too few runs).

  Args:
    table: the ranked rows (dicts, with `method` and `base_method`).
    scores: {metric: {row method: one [runs] array per target}}.
    seeds: {row method: one [runs] list of seeds per target}.
  """
  for r in table:
    ppo = names_lib.same_network_ppo(r['base_method'])
    r['transfer_ratio'] = r['forward_transfer'] = None
    if ppo not in scores['area']:
      r['vs_same_network'] = None
      continue
    # As the groups: no interval from fewer than `stats.MIN_RUNS` runs on a
    # target, on either side (one run collapses it to a point).
    fewest = min(len(np.atleast_1d(x)) for m in (r['method'], ppo)
                 for x in scores['area'][m])
    if fewest < stats.MIN_RUNS:
      r['vs_same_network'] = None if ppo == r['method'] else {
          'reference': ppo, 'difference': None, 'metrics': None,
          'paired': None, 'too_few': f'{fewest} run(s) on a target, fewer '
          f'than the {stats.MIN_RUNS} an interval takes'}
      continue
    paired = seeds[r['method']] == seeds[ppo]
    r.update(metrics_lib.ratios(scores['area'][r['method']],
                                scores['area'][ppo], paired, reps=reps))
    if ppo == r['method']:
      r['vs_same_network'] = None
      continue
    diffs = {m: list(_difference(r['method'], ppo, scores[m], seeds, reps)[0])
             for m in metrics_lib.METRICS}
    r['vs_same_network'] = {'reference': ppo, 'difference': diffs[rank_by],
                            'metrics': diffs, 'paired': paired}


def _board(tier, protocol, rows, targets, budget_check, reps, rank_by,
           threshold):
  """One board: its ranked rows, groups, matrices and refusals."""
  budget = board_rows.reference_budget(tier, protocol)
  if budget is None:  # Off the reference tiers: its complete rows' budget.
    seen = collections.Counter(
        json.dumps(board_rows.entry_budget(r.entries[targets[0]]), sort_keys=True)
        for r in rows if all(t in r.entries for t in targets))
    budget = json.loads(seen.most_common(1)[0][0]) if seen else None
  if threshold is None:
    threshold = tiers.threshold_of(tier)
  ranked, unranked = [], {}
  for row in rows:
    why = board_rows.refusal(row, targets, budget, budget_check)
    if why:
      command = board_rows.entry_command(tier, protocol, row.method)
      unranked[row.name] = {'why': why, 'yours': row.yours,
                            'command': command}
    else:
      ranked.append(row)
  table, seeds, curve_phases = [], {}, {}
  scores = {m: {} for m in metrics_lib.METRICS}
  for row in ranked:
    entry = {'method': row.name, 'yours': row.yours,
             'base_method': row.method,
             'network': names_lib.network_of(row.method),
             'targets': len(targets),
             'runs': int(sum(row.entries[t]['num_seeds'] for t in targets))}
    by_metric, phases = _metric_scores(row, targets, threshold)
    for m in metrics_lib.METRICS:
      scores[m][row.name] = by_metric[m]
      entry[m] = list(stats.aggregate_iqm(by_metric[m], reps=reps))
    entry['reached'] = metrics_lib.reached_share(phases, threshold)
    # The learning curve: the aggregate IQM of each phase, [IQM, lo, hi];
    # the interval (a sort of `reps` resamples) below, for the rows the
    # curves figure draws, None for the others.
    entry['curve'] = [
        [round(stats.iqm(np.concatenate([p[:, k] for p in phases])), 4),
         None, None] for k in range(results_lib.NUM_PHASES)]
    curve_phases[row.name] = phases
    table.append(entry)
    seeds[row.name] = board_rows.seeds_of(row, targets)
  # Best first; ties by area, then final success.
  sign = 1 if rank_by in metrics_lib.LOWER_IS_BETTER else -1
  table.sort(key=lambda r: (sign * r[rank_by][0], -r['area'][0],
                            -r['final'][0]))
  groups = assign_groups(table, scores[rank_by], seeds, reps=reps)
  order = [r['method'] for r in table]
  ranking = {m: _oriented(rank_by, scores[rank_by][m]) for m in order}
  improvement = improvement_matrix(ranking, order, reps=reps)
  same_network(table, scores, seeds, rank_by, reps)
  # The curves figure's rows get each phase's interval (the first and last
  # phases' are the jumpstart's and final's: the same resamples).
  for r in curve_rows(table):
    r['curve'] = [[round(v, 4) for v in c] for c in metrics_lib.iqm_curve(
        curve_phases[r['method']], reps=reps)]
  for r in table:
    r['p_vs_ppo'] = improvement[r['method']].get('ppo')
    r['cost'] = None if r['yours'] else cost_ratio(tier, r['method'])
  taus = THRESHOLDS
  oriented_taus = _oriented(rank_by, [taus])[0]
  # Bands for the rows the profile panel draws in colour (`curve_rows`);
  # the others are drawn grey, without.
  bands = {r['method']: improvement_lib.performance_profile_band(
      ranking[r['method']], oriented_taus, reps=reps) for r in curve_rows(table)}
  return {
      'tier': tier, 'protocol': protocol, 'targets': list(targets),
      'budget': budget, 'budget_check': budget_check, 'reps': reps,
      'rank_by': rank_by, 'threshold': threshold,
      'rows': table, 'unranked': unranked, 'groups': groups,
      'improvement': improvement,
      'profiles': {m: improvement_lib.performance_profile(ranking[m], oriented_taus
                                                ).round(4).tolist()
                   for m in order},
      'profile_bands': {m: [b.round(4).tolist() for b in band]
                        for m, band in bands.items()},
      'thresholds': taus.round(4).tolist()}


def build(inputs, names=None, reference=None, budget_check=True,
          reps=stats.REPS, rank_by=metrics_lib.DEFAULT_RANK_BY,
          threshold=None):
  """The leaderboard's data: one board per (tier, protocol).

  Args:
    rank_by: the metric that ranks and groups the rows, and that the
      probability of improvement and the profiles read
      (`metrics.RANK_BY`).
    threshold: the time-to-threshold level for every tier (default: each
      tier's own, `configs.tiers.THRESHOLDS`).

  Raises:
    ValueError: for bad inputs, an unknown `rank_by`, a threshold outside
      (0, 1), or no row ranked on any tier.
  """
  metrics_lib.check_rank_by(rank_by)
  if threshold is not None:
    threshold = metrics_lib.check_threshold(threshold)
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
                           reps, rank_by, threshold))
  if not any(b['rows'] for b in boards):
    first = next(((m, u) for b in boards for m, u in b['unranked'].items()),
                 None)
    hint = f' ({first[0]}: {first[1]["why"]})' if first else ''
    raise ValueError('No row is ranked on any tier' + hint + '; a tier needs '
                     'every one of its targets at its reference budget '
                     '(python -m launch.run --config=configs/tier.py:paper '
                     'trains one).')
  return boards

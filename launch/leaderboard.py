"""Every method ranked per tier, with intervals: the suite's leaderboard.

    python -m launch.leaderboard REPORTS_OR_WORKDIRS... [--names=...] [--out=DIR]
    python -m launch.leaderboard --references [WORKDIR...] [--out=DIR]

Inputs are reports (`report.json`, `ref:NAME`) or workdirs; `--references`
adds the shipped reference scores of both tiers, so that a user's own
workdirs join the boards beside them.

- A tier is its set of targets: the paper's eight (Tables III and IV) and
  the transfer ladder's four (`configs/ladder.py`); targets of neither form
  a tier of their own, named by the experiment that ran them. An input
  joins every tier whose targets it holds, whatever its experiment is
  called.
- A row is one method (or the label `--names` gives an input). A method's
  entries from several inputs combine into one row, so that four sweeps of
  one method, one per paper experiment, make one row of the paper tier. A
  row that mixes settings (protocols, budgets, or the inputs' recorded
  configs) is refused, not combined. A user's row whose name a reference
  row has too is called `NAME (yours)`.
- A row is ranked only on every target of its tier, at the tier's
  reference budget: the episodes, time limit, budget unit and number of
  runs of the shipped references of that tier and protocol (the protocol
  is the board's). `--nobudget_check` ranks other budgets too, and says so.
  A refusal is one line naming what differs and the command
  (`configs/tier.py`) that trains an entry at the reference budget.
- Rank: rliable's aggregate IQM of final success (the interquartile mean
  over all runs of all the tier's targets pooled), with a 95% stratified
  bootstrap interval (`stats.REPS` resamples); the 40% phase beside it.
- Groups: walking down the ranking, a method opens a new group when the
  95% interval of its aggregate-IQM difference from the current group's
  leader excludes 0. The interval is the paired stratified bootstrap where
  the two rows' runs share seeds on every target (checked from the
  entries' `job_seeds`), else the unpaired one, and the board says which.
- Also: rliable's probability of improvement of every method over every
  other, with intervals, and performance profiles (the fraction of runs
  above each final-success level) with their bootstrap bands.

Writes `leaderboard.md`, `.json` and `.png` into `--out` (default `.`),
says where, and prints a short summary: each of your rows' rank, group
and P(> PPO).
"""

import collections
import functools
import json
import os

from absl import app
from absl import flags
import numpy as np

import baselines
from configs import ladder as ladder_config
from configs import protocols
from launch import names as names_lib
from launch import plots
from launch import results as results_lib
from launch import stats
from launch import workdir as workdir_lib
from hetero_suite import atomic

PAPER_TIER = 'paper'
LADDER_TIER = 'ladder'
PHASES = {'final': 4, '40%': 1}
THRESHOLDS = np.linspace(0.0, 1.0, 21)
# What a reference budget is (the protocol is the board's own key).
BUDGET_KEYS = ('episodes', 'time_limit', 'budget_unit', 'num_seeds')
YOURS = ' (yours)'
# What a row costs (`python -m benchmarks.cost`): per tier, each method's
# time per 1,000 env steps as a ratio to MLP PPO, measured in one run.
COST_PATH = os.path.join(os.path.dirname(os.path.abspath(baselines.__file__)),
                         'cost', 'cost.json')
# The transfer methods that have no row on a network over the links, and
# why: said on the board where its cell would be.
NOT_ON_MODULAR = {
    'finetune': 'transplants the source\'s MLP weights into the target\'s '
                'MLP (weight surgery), which a network over the links cannot '
                'take',
    'source_policy': 'acts with the source\'s MLP policy itself and learns '
                     'nothing, so it has no network of its own to change',
}


def paper_targets():
  return tuple(t for table in baselines.paper_tables().values()
               for t in table['targets'])


@functools.lru_cache(maxsize=1)
def reference_tiers():
  """{tier: its targets}: the paper's eight and the ladder's four."""
  return {PAPER_TIER: paper_targets(),
          LADDER_TIER: tuple(ladder_config.get_config().targets.split(','))}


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
  for name in results_lib.reference_names():
    path = os.path.join(baselines.SCORES_DIR, f'{name}.json')
    _, entries, _, _ = results_lib.load_input(path)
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


def _describe(budget):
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
  # command trains the same row (`launch.names.command_flags`).
  flags_ = ' '.join(names_lib.command_flags(base))
  return (f'python -m launch.run --config=configs/tier.py:{arg} '
          f'{flags_} (with your own overrides)')


def _input_settings(path):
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
  return {k: v for k, v in workdir_lib._result_config(config).items()  # pylint: disable=protected-access
          if k != 'name'}


def _settings_difference(settings):
  """The top-level keys on which recorded settings differ, or None."""
  known = [s for s in settings if s is not None]
  keys = sorted({k for s in known for k in s
                 if len({json.dumps(t.get(k), sort_keys=True)
                         for t in known}) > 1})
  return ', '.join(keys) or None


class _Row:
  """One row's entries, {target: entry}, and where they came from."""

  def __init__(self, name, method, yours):
    self.name, self.method, self.yours = name, method, yours
    self.entries, self.inputs, self.settings = {}, {}, []


def gather(inputs, names=None, reference=None):
  """{tier: {row name: _Row}} of the inputs.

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
    reference = [i.startswith(results_lib.REFERENCE_PREFIX) for i in inputs]
  paths = results_lib.resolve_inputs(inputs)
  own = [p for p, r in zip(paths, reference, strict=True) if not r]
  if names and len(names) != len(own):
    raise ValueError(f'--names gives {len(names)} names for {len(own)} '
                     'inputs that are not references.')
  labels = iter(names or [None] * len(own))
  tiers = collections.defaultdict(dict)
  for path, ref in zip(paths, reference, strict=True):
    label = None if ref else next(labels)
    experiment, entries, _, _ = results_lib.load_input(path)
    settings = None if ref else _input_settings(path)
    methods = sorted({e['method'] for e in entries})
    for e in entries:
      if ref or not names:
        name = e['method']
      else:
        name = label if len(methods) == 1 else f'{label}/{e["method"]}'
      tier = tier_of(e['target'], experiment)
      row = tiers[tier].setdefault((name, not ref),
                                   _Row(name, e['method'], not ref))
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


def _scores(row, targets, phase):
  return [results_lib.phase_scores(row.entries[t], phase) for t in targets]


def _seeds(row, targets):
  return [results_lib.entry_seeds(row.entries[t]) for t in targets]


def _refusal(row, targets, budget, budget_check):
  """Why `row` is not ranked on a tier of `targets`, or None."""
  missing = [t for t in targets if t not in row.entries]
  if missing:
    return (f'on {len(targets) - len(missing)} of {len(targets)} targets '
            f'(missing {", ".join(missing)})')
  entries = [row.entries[t] for t in targets]
  for phase in PHASES.values():
    scores = _scores(row, targets, phase)
    if any(s is None or not np.isfinite(s).all() for s in scores):
      return ('has no score in some phase (fewer episodes than the '
              f'{results_lib.NUM_PHASES} phases, or a report without '
              'per-run phases)')
  protocols_seen = sorted({str(e.get('protocol')) for e in entries})
  if len(protocols_seen) > 1:
    return f'mixes protocols ({", ".join(protocols_seen)}) across targets'
  budgets = {json.dumps(entry_budget(e), sort_keys=True) for e in entries}
  if len(budgets) > 1:
    return ('mixes budgets across targets ('
            + ' vs '.join(_describe(json.loads(b)) for b in sorted(budgets))
            + ')')
  differs = _settings_difference(row.settings)
  if differs:
    return f'mixes settings across its inputs ({differs} differ)'
  if budget_check and budget is not None:
    differs = _budget_difference(entry_budget(entries[0]), budget)
    if differs:
      return f'not at the reference budget: {differs}'
  return None


def _pairs(a, b, targets):
  """Whether rows a and b have run k under one seed on every target."""
  return _seeds(a, targets) == _seeds(b, targets)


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
  hi] (the row minus PPO on its network, `launch.names.same_network_ppo`:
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
  """{x: {y: [P(x > y), lo, hi]}} of final success, for x != y.

  Each pair is resampled once: P(y > x) = 1 - P(x > y) in every resample,
  so its interval is the mirror image.
  """
  out = {x: {} for x in order}
  for i, x in enumerate(order):
    for y in order[i + 1:]:
      p, lo, hi = stats.probability_of_improvement(final[x], final[y],
                                                   reps=reps)
      out[x][y] = [p, lo, hi]
      out[y][x] = [1 - p, 1 - hi, 1 - lo]
  return out


def _board(tier, protocol, rows, targets, budget_check, reps):
  """One board: its ranked rows, groups, matrices and refusals."""
  budget = reference_budget(tier, protocol)
  if budget is None:  # Off the reference tiers: its complete rows' budget.
    seen = collections.Counter(
        json.dumps(entry_budget(r.entries[targets[0]]), sort_keys=True)
        for r in rows if all(t in r.entries for t in targets))
    budget = json.loads(seen.most_common(1)[0][0]) if seen else None
  ranked, unranked = [], {}
  for row in rows:
    why = _refusal(row, targets, budget, budget_check)
    if why:
      command = entry_command(tier, protocol, row.method)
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
    for name, phase in PHASES.items():
      entry[name] = list(stats.aggregate_iqm(_scores(row, targets, phase),
                                             reps=reps))
    table.append(entry)
    scores[row.name] = _scores(row, targets, PHASES['final'])
    seeds[row.name] = _seeds(row, targets)
  table.sort(key=lambda r: -r['final'][0])
  groups = assign_groups(table, scores, seeds, reps=reps)
  order = [r['method'] for r in table]
  improvement = improvement_matrix(scores, order, reps=reps)
  same_network(table, scores, seeds, reps=reps)
  for r in table:
    r['p_vs_ppo'] = improvement[r['method']].get('ppo')
    r['cost'] = None if r['yours'] else cost_ratio(tier, r['method'])
  bands = {m: stats.performance_profile_band(scores[m], THRESHOLDS, reps=reps)
           for m in order}
  return {
      'tier': tier, 'protocol': protocol, 'targets': list(targets),
      'budget': budget, 'budget_check': budget_check, 'reps': reps,
      'rows': table, 'unranked': unranked, 'groups': groups,
      'improvement': improvement,
      'profiles': {m: stats.performance_profile(scores[m], THRESHOLDS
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
  order = list(reference_tiers())  # The paper's tier first, then the rest.
  tiers = gather(inputs, names, reference)
  for tier in sorted(tiers, key=lambda t: (order.index(t) if t in order
                                           else len(order), t)):
    rows = tiers[tier]
    targets = reference_tiers().get(tier) or tuple(sorted(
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


def _cell(v):
  return f'{v[0]:.2f} [{v[1]:.2f}, {v[2]:.2f}]'


def _diff_cell(row):
  if row.get('ungrouped'):
    return f'ungrouped: {row["ungrouped"]}'
  if row['vs_leader'] is None:
    return 'leader'
  # `vs_leader` is the leader minus the row; the cell reads the row minus
  # the leader, so that a row behind its leader shows a negative number.
  d = [-row['vs_leader'][0], -row['vs_leader'][2], -row['vs_leader'][1]]
  mark = '' if row['paired'] else ' (unpaired)'
  return f'{d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}]{mark}'


def _same_network_cell(row):
  """`+0.012 [-0.01, +0.03] vs ppo_smp`, the row minus PPO on its network;
  `reference` for that PPO; `-` where that PPO is not on the board."""
  same = row.get('vs_same_network')
  if same is None:
    ppo = names_lib.same_network_ppo(row['base_method'])
    return 'reference' if ppo == row['method'] else '-'
  d = same['difference']
  mark = '' if same['paired'] else ', unpaired'
  return (f'{d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}] vs '
          f'{same["reference"]}{mark}')


def markdown(boards):
  lines = ['# Leaderboard', '']
  for b in boards:
    if not b['rows'] and not b['unranked']:
      continue
    budget = ('at ' + _describe(b['budget']) if b['budget'] else '')
    check = ('' if b['budget_check'] else
             ' The budget check is OFF (--nobudget_check): rows of other '
             'budgets are ranked too, and are not comparable.')
    lines += [f'## {b["tier"]} tier, {b["protocol"]} protocol', '',
              f'{len(b["targets"])} targets: {", ".join(b["targets"])}; '
              f'ranked {budget}.{check}', '',
              f'{b["groups"]} groups. Rank: rliable\'s aggregate IQM of '
              'final success (all runs of all targets pooled), 95% '
              f'stratified bootstrap ({b["reps"]:,} resamples). Groups: '
              'walking down the ranking, a method opens a new group when '
              'the 95% interval of its difference from the current group\'s '
              'leader excludes 0 (paired bootstrap: run k of both methods '
              'shares seed k on every target; "unpaired" where the seeds do '
              'not pair).', '',
              '| rank | group | method | final success IQM [95% CI] | '
              'vs group leader (row - leader) [95% CI] | '
              '40% phase [95% CI] | '
              'P(> PPO) [95% CI] | vs PPO on the same network [95% CI] | '
              'cost (x MLP PPO) | runs |',
              '|---:|---:|---|---|---|---|---|---|---:|---:|']
    for k, r in enumerate(b['rows'], 1):
      name = f'**{r["method"]}**' if r['yours'] else r['method']
      p = _cell(r['p_vs_ppo']) if r['p_vs_ppo'] else '-'
      cost = f'{r["cost"]:.2f}' if r.get('cost') else '-'
      group = '-' if r['group'] is None else r['group']
      lines.append(f'| {k} | {group} | {name} | {_cell(r["final"])} | '
                   f'{_diff_cell(r)} | {_cell(r["40%"])} | {p} | '
                   f'{_same_network_cell(r)} | {cost} | {r["runs"]} |')
    for method, u in b['unranked'].items():
      lines.append(f'| - | - | {method} (not ranked: {u["why"]}) '
                   '| | | | | | | |')
    # The networks over the links (not the MLP, nor its controls, which
    # take the source's MLP weights as the MLP does).
    networks = sorted(n for n in {r['network'] for r in b['rows']}
                      if not n.startswith(names_lib.DEFAULT_NETWORK))
    if networks:
      lines += [''] + [
          f'No row of {method} on {" or ".join(networks)}: it {why}.'
          for method, why in NOT_ON_MODULAR.items()
          if any(r['base_method'] == method for r in b['rows'])]
    order = [r['method'] for r in b['rows']]
    if len(order) > 1:
      lines += ['', 'Probability of improvement, P(row > column) of final '
                'success [95% CI]:', '',
                '| | ' + ' | '.join(order) + ' |',
                '|---|' + '---|' * len(order)]
      for x in order:
        cells = ['-' if x == y else _cell(b['improvement'][x][y])
                 for y in order]
        lines.append(f'| {x} | ' + ' | '.join(cells) + ' |')
    lines.append('')
  lines += ['Final success: each run\'s mean success over the last fifth of '
            'its episodes. A row is its method and its network: a name '
            'without @ trains Table II\'s MLP (or the network in its name: '
            'ppo_smp, modular_finetune_transformer), METHOD@NETWORK another '
            '(apgt_a0.5@smp). vs PPO on the same network: the row\'s '
            'aggregate IQM minus that of PPO on its network (ppo for an MLP '
            'row, ppo_smp for an SMP row), paired bootstrap. Cost: time per '
            '1,000 env steps as a ratio to MLP PPO, measured side by side '
            'in one run on one target of the tier (python -m '
            'benchmarks.cost), never from the rows\' own job times, which '
            'were taken on other machines under other loads. '
            'P(X > Y): rliable\'s probability of improvement, '
            'the chance that a run of X beats a run of Y on a target (ties '
            'half), averaged over targets, with rliable\'s stratified '
            'independent bootstrap. Performance profiles: the fraction of '
            'runs whose final success exceeds each level, with 95% '
            'pointwise bootstrap bands (leaderboard.png). Made by python -m '
            'launch.leaderboard.', '']
  return '\n'.join(lines)


def summary(boards):
  """A few lines per board: its leader and each of your rows' place."""
  lines = []
  for b in boards:
    rows = b['rows']
    head = f'{b["tier"]} tier, {b["protocol"]} protocol: '
    if rows:
      head += (f'{len(rows)} ranked in {b["groups"]} groups; first '
               f'{rows[0]["method"]} {_cell(rows[0]["final"])}')
    else:
      head += 'nothing ranked'
    if not b['budget_check']:
      head += ' (budget check off)'
    lines.append(head)
    for k, r in enumerate(rows, 1):
      if r['yours']:
        p = (f', P(> ppo) {_cell(r["p_vs_ppo"])}' if r['p_vs_ppo']
             else '')
        group = (f'group {r["group"]}' if r['group'] is not None else
                 f'ungrouped ({r["ungrouped"]})')
        lines.append(f'  {r["method"]}: rank {k} of {len(rows)}, {group}, '
                     f'IQM {_cell(r["final"])}{p}')
    for method, u in b['unranked'].items():
      if u['yours']:
        how = f'; to enter it: {u["command"]}' if u['command'] else ''
        lines.append(f'  {method}: not ranked: {u["why"]}{how}')
  return '\n'.join(lines)


def plot(boards, path):
  """Per ranked tier: each method's IQM and interval, and the performance
  profiles with their bands; your rows in bold, and your entries that are
  not ranked named beneath."""
  plt = plots.pyplot()
  shown = [b for b in boards if b['rows']]
  height = max(3.2, 0.32 * max(len(b['rows']) for b in shown) + 1.2)
  fig, axes = plt.subplots(len(shown), 2, squeeze=False,
                           figsize=(11.5, height * len(shown)),
                           gridspec_kw={'width_ratios': [1, 1.15]})
  for (ax, ax_p), b in zip(axes, shown, strict=True):
    rows = b['rows']
    y = np.arange(len(rows))[::-1]
    for yk, r in zip(y, rows, strict=True):
      color = plots.method_color(r['method'])
      lo, hi = r['final'][1], r['final'][2]
      ax.plot([lo, hi], [yk, yk], color=color, linewidth=6, alpha=0.55,
              solid_capstyle='butt')
      ax.plot([r['final'][0]], [yk], marker='|', markersize=14,
              color='black')
    ax.set_yticks(y)
    ax.set_yticklabels([f'{r["method"]}  (group {r["group"]})'
                        if r['group'] is not None else
                        f'{r["method"]}  (ungrouped)' for r in rows],
                       fontsize=8)
    for label, r in zip(ax.get_yticklabels(), rows, strict=True):
      if r['yours']:
        label.set_fontweight('bold')
    ax.set_xlim(0, 1)
    # Your entries that are not ranked, named under the ranking, so that
    # the figure shows where they went.
    yours = [m for m, u in b['unranked'].items() if u['yours']]
    if yours:
      ax.text(0, -0.16, 'not ranked (see leaderboard.md): ' + ', '.join(yours),
              transform=ax.transAxes, fontsize=8, fontweight='bold',
              va='top')
    ax.set_xlabel('final success, aggregate IQM (95% CI)', fontsize=9)
    ax.set_title(f'{b["tier"]} tier ({b["protocol"]} protocol)', fontsize=10,
                 loc='left')
    ax.grid(axis='x', alpha=0.3)
    taus = np.asarray(b['thresholds'])
    for r in rows:
      m = r['method']
      ppo = plots.is_ppo(m)
      color = plots.method_color(m)
      ax_p.plot(taus, b['profiles'][m], color=color,
                linestyle='--' if ppo else '-',
                linewidth=2.4 if r['yours'] else (1.8 if ppo else 1.2),
                label=m, zorder=3 if ppo or r['yours'] else 2)
      lo, hi = b['profile_bands'][m]
      ax_p.fill_between(taus, lo, hi, color=color, alpha=0.10, linewidth=0)
    ax_p.set_xlim(0, 1)
    ax_p.set_ylim(0, 1)
    ax_p.set_xlabel('final success level tau', fontsize=9)
    ax_p.set_ylabel('fraction of runs above tau', fontsize=9)
    ax_p.set_title('performance profiles (95% bands)', fontsize=10,
                   loc='left')
    ax_p.legend(fontsize=7, frameon=False, loc='center left',
                bbox_to_anchor=(1.02, 0.5))
  fig.tight_layout()
  plots.save(fig, path)


def plot_cost(boards, path):
  """Per tier with measured costs: each ranked row's final success (IQM
  and interval) against its cost ratio to MLP PPO, on a log scale, with
  the Pareto front (no row cheaper and at least as good) drawn and its
  rows named in bold. Returns False, writing nothing, where no row has a
  cost."""
  shown = [b for b in boards if any(r.get('cost') for r in b['rows'])]
  if not shown:
    return False
  plt = plots.pyplot()
  fig, axes = plt.subplots(1, len(shown), squeeze=False,
                           figsize=(6.6 * len(shown), 5.4))
  for ax, b in zip(axes[0], shown, strict=True):
    rows = [r for r in b['rows'] if r.get('cost')]
    points = [(r['cost'], r['final'][0]) for r in rows]
    front = pareto_front(points)
    for k, r in enumerate(rows):
      color = plots.method_color(r['method'])
      x, y = points[k]
      ax.errorbar([x], [y], yerr=[[y - r['final'][1]], [r['final'][2] - y]],
                  fmt='o', color=color, markersize=5, capsize=2,
                  linewidth=1)
      ax.annotate(r['method'], (x, y), xytext=(4, 3),
                  textcoords='offset points', fontsize=6.5,
                  fontweight='bold' if k in front else 'normal')
    fx = [points[k][0] for k in front]
    fy = [points[k][1] for k in front]
    ax.step(fx + [max(p[0] for p in points) * 1.15], fy + [fy[-1]],
            where='post', color='black', linewidth=1, alpha=0.6,
            label='Pareto front')
    ax.set_xscale('log')
    # Plain ratios on the log axis (0.5, 1, 2, ...), not powers of ten.
    ticks = [t for t in (0.25, 0.5, 1, 2, 3, 5, 8, 12, 20)
             if min(p[0] for p in points) / 1.3 <= t
             <= max(p[0] for p in points) * 1.3]
    ax.set_xticks(ticks, [f'{t:g}x' for t in ticks])
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_ylim(0, 1)
    ax.set_xlabel('cost per env step, x MLP PPO (log; python -m '
                  'benchmarks.cost)', fontsize=9)
    ax.set_ylabel('final success, aggregate IQM (95% CI)', fontsize=9)
    ax.set_title(f'{b["tier"]} tier: success against cost', fontsize=10,
                 loc='left')
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=8, frameon=False, loc='lower right')
  fig.tight_layout()
  plots.save(fig, path)
  return True


def reference_inputs():
  """The `ref:` names of both tiers' shipped references (short names:
  the protocol of the first workdir given, else the default one)."""
  experiments = dict.fromkeys(e for t in baselines.paper_tables().values()
                              for e in t['experiments'])
  inputs = [f'ref:{e}' for e in experiments]
  if LADDER_TIER in set(results_lib.reference_names()):
    inputs.append(f'ref:{LADDER_TIER}')
  return inputs


def main(argv):
  inputs = list(argv[1:])
  if flags.FLAGS.references:
    inputs += reference_inputs()
  if not inputs:
    raise SystemExit('error: give reports or workdirs, or --references '
                     '(e.g. python -m launch.leaderboard --references '
                     'WORKDIR).')
  try:
    boards = build(inputs, names=flags.FLAGS.names,
                   budget_check=flags.FLAGS.budget_check)
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  out = flags.FLAGS.out
  os.makedirs(out, exist_ok=True)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.json'), 'w') as f:
    json.dump({'boards': boards}, f, indent=1)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.md'), 'w') as f:
    f.write(markdown(boards))
  plot(boards, os.path.join(out, 'leaderboard.png'))
  costs = plot_cost(boards, os.path.join(out, 'leaderboard_cost.png'))
  print(summary(boards))
  files = ('leaderboard.md, leaderboard.json, leaderboard.png and '
           'leaderboard_cost.png' if costs else
           'leaderboard.md, leaderboard.json and leaderboard.png')
  print(f'wrote {files} to {os.path.abspath(out)}')


if __name__ == '__main__':
  flags.DEFINE_string('out', '.', 'Where leaderboard.md, .json and .png go.')
  flags.DEFINE_bool('references', False, 'Add the shipped reference scores '
                    'of both tiers.')
  flags.DEFINE_list('names', None, 'A row label per input that is not a '
                    'reference, in order (default: the method names).')
  flags.DEFINE_bool('budget_check', True, 'Rank only rows at their tier\'s '
                    'reference budget (--nobudget_check ranks any budget, '
                    'and says so).')
  app.run(main)

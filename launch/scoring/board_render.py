"""The board as text: leaderboard.md and the command's short summary."""

from launch.scoring import board_rows
from launch.scoring import names as names_lib
from launch.scoring import stats


# The transfer methods that have no row on a network over the links, and
# why: said on the board where its cell would be.
NOT_ON_MODULAR = {
    'finetune': 'transplants the source\'s MLP weights into the target\'s '
                'MLP (weight surgery), which a network over the links cannot '
                'take',
    'source_policy': 'acts with the source\'s MLP policy itself and learns '
                     'nothing, so it has no network of its own to change',
}

# Rows whose method was chosen on one of the board's targets, and where: a
# score that includes the target a method was picked on is read with that in
# mind, so the board says it under the table.
CHOSEN_ON = {
    'modular_critic_smp': (
        'reacher4/g', 'the reacher4/g diagnostic '
        '(baselines/diagnostics/paper/modular_finetune_parts/) tried four '
        'variants there, each resetting one part of the distilled start '
        '(actor and log std, log std, critic, normaliser), and the best, '
        'a fresh actor and log std, was kept as this method, before any '
        'measurement on another target'),
}


def _cell(v):
  return f'{v[0]:.2f} [{v[1]:.2f}, {v[2]:.2f}]'


def _diff_cell(row):
  if row.get('ungrouped'):
    return f'ungrouped: {row["ungrouped"]}'
  if row['vs_leader'] is None:
    return 'leader'
  # `vs_leader` is the leader minus the row; the cell reads the row minus
  # the leader (behind it: negative, or positive for time to threshold,
  # where less is better).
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
  if same.get('too_few'):
    return f'no interval vs {same["reference"]}: {same["too_few"]}'
  d = same['difference']
  mark = '' if same['paired'] else ', unpaired'
  return (f'{d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}] vs '
          f'{same["reference"]}{mark}')


# How each metric is named in a column, and said under the board.
LABELS = {'area': 'area', 'jumpstart': 'jumpstart', 'final': 'final success',
          'time_to_threshold': 'time to threshold'}
DEFINITIONS = (
    'Each run is read from its five phases (its mean success over each '
    'fifth of its episodes): area, the mean of the five, the area under its '
    'success curve over the budget (Taylor & Stone 2009\'s total reward, in '
    '[0, 1]); jumpstart, the first phase; final success, the last; time to '
    'threshold, the fraction of the budget at which its curve, linear '
    'between the phases\' midpoints (0.1, 0.3, ..., 0.9), first reaches the '
    'tier\'s threshold (configs/tiers.py; --threshold), 0.1 for a run there '
    'in its first phase, and censored at 1.0 for a run that never gets there '
    '(lower is better; "reached": the share of runs that got there). Each is '
    'aggregated as rliable\'s IQM over all runs of all targets pooled. '
    'Transfer ratio: the row\'s area IQM over that of PPO on its network; '
    'forward transfer (Continual World): (A - A_ref) / (1 - A_ref) of the '
    'same two areas; their intervals from the same resamples, paired where '
    'seeds pair.')


def _header(metric):
  return LABELS[metric] + (' (lower is better)' if metric ==
                           'time_to_threshold' else '')


def _metric_cell(r, metric):
  cell = _cell(r[metric])
  if metric == 'time_to_threshold':
    cell += f' ({r["reached"]:.0%} reached)'
  return cell


def _ratio_cell(v, sign=''):
  """`1.14 [1.11, 1.16]` (`sign='+'`: `+0.22 [+0.19, +0.25]`); an end that
  a resample leaves unbounded reads `unbounded`, no reference `-`."""
  if v is None:
    return '-'
  ends = ['unbounded' if e is None else f'{e:{sign}.2f}' for e in v[1:]]
  return f'{v[0]:{sign}.2f} [{ends[0]}, {ends[1]}]'


def _vs_ppo_table(b):
  """Each row minus PPO on its network in every metric: the table that
  says where transfer helps (the start, the area, the end)."""
  rows = [r for r in b['rows'] if r.get('vs_same_network')]
  if not rows:
    return []
  metrics = [b['rank_by']] + [m for m in LABELS if m != b['rank_by']]
  lines = ['', 'Each row minus PPO on its network (paired bootstrap where '
           'seeds pair), per metric [95% CI]; for time to threshold a '
           'negative number is faster:', '',
           '| method | PPO | ' + ' | '.join(LABELS[m] for m in metrics)
           + ' | transfer ratio | forward transfer |',
           '|---|---|' + '---|' * (len(metrics) + 2)]
  for r in rows:
    same = r['vs_same_network']
    if same.get('too_few'):
      lines.append(f'| {r["method"]} | {same["reference"]} | no interval: '
                   f'{same["too_few"]} |' + ' |' * (len(metrics) + 1))
      continue
    cells = [_signed(same['metrics'][m]) for m in metrics]
    mark = '' if same['paired'] else ' (unpaired)'
    lines.append(f'| {r["method"]} | {same["reference"]}{mark} | '
                 + ' | '.join(cells) + f' | {_ratio_cell(r["transfer_ratio"])}'
                 f' | {_ratio_cell(r["forward_transfer"], "+")} |')
  return lines


def _signed(d):
  return f'{d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}]'


def markdown(boards):
  lines = ['# Leaderboard', '']
  for b in boards:
    if not b['rows'] and not b['unranked']:
      continue
    rank_by = b['rank_by']
    others = [m for m in LABELS if m != rank_by]
    budget = ('at ' + board_rows.describe(b['budget']) if b['budget'] else '')
    check = ('' if b['budget_check'] else
             ' The budget check is OFF (--nobudget_check): rows of other '
             'budgets are ranked too, and are not comparable.')
    lower = (' (lower is better)' if rank_by == 'time_to_threshold' else '')
    lines += [f'## {b["tier"]} tier, {b["protocol"]} protocol', '',
              f'{len(b["targets"])} targets: {", ".join(b["targets"])}; '
              f'ranked {budget}.{check}', '',
              f'{b["groups"]} groups, ranked by {LABELS[rank_by]}{lower} '
              f'(--rank_by); time to threshold at success '
              f'{b["threshold"]:g}. Rank: rliable\'s aggregate IQM '
              '(all runs of all targets pooled), 95% '
              f'stratified bootstrap ({b["reps"]:,} resamples). Groups: '
              'walking down the ranking, a method opens a new group when '
              'the 95% interval of its difference from the current group\'s '
              'leader excludes 0 (paired bootstrap: run k of both methods '
              'shares seed k on every target; "unpaired" where the seeds do '
              'not pair).', '',
              f'| rank | group | method | {_header(rank_by)} IQM [95% CI] | '
              'vs group leader (row - leader) [95% CI] | '
              + ' | '.join(f'{_header(m)} [95% CI]' for m in others) + ' | '
              'P(> PPO) [95% CI] | vs PPO on the same network [95% CI] | '
              'cost (x MLP PPO) | runs |',
              '|---:|---:|---|---|---|---|---|---|---|---|---:|---:|']
    for k, r in enumerate(b['rows'], 1):
      name = f'**{r["method"]}**' if r['yours'] else r['method']
      p = _cell(r['p_vs_ppo']) if r['p_vs_ppo'] else '-'
      cost = f'{r["cost"]:.2f}' if r.get('cost') else '-'
      group = '-' if r['group'] is None else r['group']
      lines.append(f'| {k} | {group} | {name} | {_metric_cell(r, rank_by)} | '
                   f'{_diff_cell(r)} | '
                   + ' | '.join(_metric_cell(r, m) for m in others)
                   + f' | {p} | {_same_network_cell(r)} | {cost} | '
                   f'{r["runs"]} |')
    for method, u in b['unranked'].items():
      lines.append(f'| - | - | {method} (not ranked: {u["why"]}) '
                   '| | | | | | | | | |')
    lines += _vs_ppo_table(b)
    # The networks over the links (not the MLP, nor its controls, which
    # take the source's MLP weights as the MLP does).
    networks = sorted(n for n in {r['network'] for r in b['rows']}
                      if not n.startswith(names_lib.DEFAULT_NETWORK))
    if networks:
      lines += [''] + [
          f'No row of {method} on {" or ".join(networks)}: it {why}.'
          for method, why in NOT_ON_MODULAR.items()
          if any(r['base_method'] == method for r in b['rows'])]
    chosen = [(r['method'], CHOSEN_ON[r['method']]) for r in b['rows']
              if r['method'] in CHOSEN_ON]
    if chosen:
      lines += [''] + [
          f'{method} was chosen on {target}'
          + (', a target of this tier' if target in b['targets'] else '')
          + f': {why}.' for method, (target, why) in chosen]
    order = [r['method'] for r in b['rows']]
    if len(order) > 1:
      better = ('reaching the threshold sooner' if
                b['rank_by'] == 'time_to_threshold' else LABELS[b['rank_by']])
      lines += ['', f'Probability of improvement, P(row > column) of '
                f'{better} [95% CI]:', '',
                '| | ' + ' | '.join(order) + ' |',
                '|---|' + '---|' * len(order)]
      for x in order:
        cells = ['-' if x == y else _cell(b['improvement'][x][y])
                 for y in order]
        lines.append(f'| {x} | ' + ' | '.join(cells) + ' |')
    lines.append('')
  lines += [DEFINITIONS + ' A row is its method and its network: a name '
            'without @ trains Table II\'s MLP (or the network in its name: '
            'ppo_smp, modular_finetune_transformer), METHOD@NETWORK another '
            '(apgt_a0.5@smp). vs PPO on the same network: the row\'s '
            'aggregate IQM of the ranking metric minus that of PPO on its '
            'network (ppo for an MLP row, ppo_smp for an SMP row), paired '
            'bootstrap; the table under the ranking gives it per metric. Cost: time per '
            '1,000 env steps as a ratio to MLP PPO, measured side by side '
            'in one run on one target of the tier (python -m '
            'benchmarks.cost), never from the rows\' own job times, which '
            'were taken on other machines under other loads. '
            'P(X > Y): rliable\'s probability of improvement, '
            'the chance that a run of X beats a run of Y on a target (ties '
            'half), averaged over targets, with rliable\'s stratified '
            'independent bootstrap, of the ranking metric. Performance '
            'profiles: the fraction of runs whose ranking metric exceeds '
            'each level (for time to threshold: that reached the threshold '
            'before each fraction of the budget), with 95% pointwise '
            'bootstrap bands (leaderboard.png). Learning curves: the '
            'aggregate IQM of success in each phase (leaderboard_curves.png). '
            'Made by python -m launch.leaderboard.', '']
  return '\n'.join(lines)


def summary(boards):
  """A few lines per board: its leader and each of your rows' place."""
  lines = []
  for b in boards:
    rows = b['rows']
    head = f'{b["tier"]} tier, {b["protocol"]} protocol: '
    # First is the first row in a group: a row of too few runs is ranked
    # by its point, but its interval says nothing, so it leads nothing.
    first = next((r for r in rows if r['group'] is not None), None)
    if first:
      head += (f'{len(rows)} ranked by {LABELS[b["rank_by"]]} in '
               f'{b["groups"]} groups; first {first["method"]} '
               f'{_cell(first[b["rank_by"]])}')
    elif rows:
      head += (f'{len(rows)} ranked by {LABELS[b["rank_by"]]}, none in a '
               f'group (each has fewer than {stats.MIN_RUNS} runs on a '
               'target)')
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
        others = ', '.join(f'{LABELS[m]} {r[m][0]:.2f}' for m in LABELS
                           if m != b['rank_by'])
        lines.append(f'  {r["method"]}: rank {k} of {len(rows)}, {group}, '
                     f'{LABELS[b["rank_by"]]} IQM {_cell(r[b["rank_by"]])}'
                     f'{p} ({others})')
    for method, u in b['unranked'].items():
      if u['yours']:
        how = f'; to enter it: {u["command"]}' if u['command'] else ''
        lines.append(f'  {method}: not ranked: {u["why"]}{how}')
  return '\n'.join(lines)

"""The board as text: leaderboard.md and the command's short summary."""

from launch.scoring import board_rows
from launch.scoring import names as names_lib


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
        '(baselines/diagnostics/paper/modular_finetune_parts/) found that '
        'the distilled policy costs modular_finetune_smp its start and the '
        'distilled critic costs nothing; the method was registered from '
        'that one target before any measurement elsewhere'),
}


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
    budget = ('at ' + board_rows.describe(b['budget']) if b['budget'] else '')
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
    chosen = [(r['method'], CHOSEN_ON[r['method']]) for r in b['rows']
              if r['method'] in CHOSEN_ON]
    if chosen:
      lines += [''] + [
          f'{method} was chosen on {target}'
          + (', a target of this tier' if target in b['targets'] else '')
          + f': {why}.' for method, (target, why) in chosen]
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

"""The paper's Sec. IV claims judged from results (`launch.claims` writes
them): each claim's paired difference from PPO on its table and phase,
its verdict, the groups of claims, source selection and the effect-size
cells."""

import json

import numpy as np

import baselines
from launch.scoring import effects
from launch.scoring import inputs as inputs_lib
from launch.scoring import names
from launch.scoring import results as results_lib


# {table: the four targets it averages}, from baselines/paper_tables.json.
TABLES = {name: tuple(t['targets'])
          for name, t in baselines.paper_tables().items()}


PHASES = {'40%': 1, 'end': 4}


# (claim, method, sign): sign +1 claims the method beats PPO, -1 that it is
# worse.
CLAIMS = (
    ('alpha 0.25, 0.5 and 0.75 beat PPO', ('apgt_a0.25', 'apgt_a0.5',
                                           'apgt_a0.75'), +1, ('40%', 'end')),
    ('alpha = 1 is worse than PPO', ('apgt_a1',), -1, ('end',)),
    ('PTF is worse than PPO', ('ptf',), -1, ('end',)),
)


SELECTION_METHOD = 'apgt_a0.5'


# The paper's transfer claim judged on a stronger learner as well: the
# methods on a network over the links against PPO on that network
# (`apgt_a0.25@smp` against `ppo_smp`), the paper's own difference from
# PPO beside it. Judged where the inputs hold those rows.
NETWORK_CLAIMS = (
    ('on smp: alpha 0.25 and 0.5 beat PPO on smp', ('apgt_a0.25',
                                                   'apgt_a0.5'), +1,
     ('40%', 'end'), 'smp'),
)


NOT_CLAIMED = "not claimed: the paper's table shows no such difference"


INCONCLUSIVE = ("inconclusive: the interval holds both 0 and the paper's "
                'difference')


def tables_present(results):
  """({table: targets} of the tables whose four targets `results` hold with
  PPO, {table: targets missing} of the others).

  Raises:
    ValueError: where no table is present, naming what each one lacks.
  """
  have = {r['target'] for r in results if r['method'] == 'ppo'}
  present, missing = {}, {}
  for table, targets in TABLES.items():
    lacking = [t for t in targets if t not in have]
    if lacking:
      missing[table] = lacking
    else:
      present[table] = targets
  if not present:
    specs = baselines.paper_tables()
    raise ValueError(
        'No table of the paper has PPO runs on all four of its targets ('
        + '; '.join(f'Table {t} lacks {", ".join(m)}'
                    for t, m in missing.items())
        + '); give the reports of '
        + ' or '.join(f'{" and ".join(specs[t]["experiments"])} (Table {t})'
                      for t in TABLES) + '.')
  return present, missing


def claim_verdict(sign, paper, lo, hi):
  """The verdict of a claim that the method is better (`sign` +1) or worse
  (-1) than PPO, where the paper's table has `paper` and our 95% interval
  is [lo, hi] (see the module docstring)."""
  if sign * paper <= effects.NO_DIFFERENCE:
    return NOT_CLAIMED
  if (lo > 0 if sign > 0 else hi < 0):
    return 'reproduced'
  if lo > 0 or hi < 0:
    return 'not reproduced: the opposite'
  # The interval holds 0: as in `effects.verdict`, it rules the paper's
  # difference out only where it does not hold it too.
  return INCONCLUSIVE if lo <= paper <= hi else (
      'not reproduced: no difference')


def judge(results, paired=True):
  """Rows {claim, table, phase, method, paper, difference, ci95, verdict};
  `paper` is the paper's own difference from PPO in that cell. Only the
  tables whose four targets the results hold with PPO are judged
  (`tables_present`); claims about methods the results do not hold on a
  table at all are left out.

  Raises:
    ValueError: where no table is present, a method is held on only some
      of a table's targets, or, `paired`, runs whose seeds differ.
  """
  rows = []
  tables = baselines.paper_tables()
  present, _ = tables_present(results)
  claims = [c + (names.DEFAULT_NETWORK,) for c in CLAIMS] + list(
      NETWORK_CLAIMS)
  for claim, methods, sign, phases, network in claims:
    reference = names.with_network('ppo', network)
    for table, targets in present.items():
      # A claim about methods the inputs do not hold on this table is not
      # judged (a study of PPO and PTF alone, say); one held on only some
      # of its targets is an error (`effects._per_run`).
      held = {r['method'] for r in results if r['target'] in targets}
      if reference not in held:
        continue
      paper_ppo = np.asarray(tables[table]['rows']['ppo']['success'])
      for phase in phases:
        k = PHASES[phase]
        for base in methods:
          method = names.with_network(base, network)
          if method not in held:
            continue
          diff, lo, hi = effects.difference(results, method, targets, k,
                                            paired, reference)
          paper = round(float(tables[table]['rows'][base]['success'][k]
                              - paper_ppo[k]), 4)
          verdict = claim_verdict(sign, paper, lo, hi)
          rows.append({'claim': claim, 'table': table, 'phase': phase,
                       'method': method, 'reference': reference,
                       'paper': paper,
                       'difference': diff, 'ci95': [lo, hi],
                       'verdict': verdict})
  return rows


def group_verdicts(rows):
  """{(claim, table): reproduced / partly / inconclusive / not reproduced},
  over the cells the paper's table claims."""
  out = {}
  for row in rows:
    out.setdefault((row['claim'], row['table']), [])
    if row['verdict'] != NOT_CLAIMED:
      out[(row['claim'], row['table'])].append(row['verdict'])
  def group(verdicts):
    if not verdicts:
      return 'not claimed'
    hits = [v == 'reproduced' for v in verdicts]
    if all(hits):
      return 'reproduced'
    if any(hits):
      return 'partly'
    # Not reproduced only where some cell shows it is not; cells that are
    # all inconclusive say nothing either way.
    return ('inconclusive' if all(v == INCONCLUSIVE for v in verdicts)
            else 'not reproduced')
  return {k: group(v) for k, v in out.items()}


def selection(results, episodes_at=500, method=SELECTION_METHOD):
  """Share of the right sources in the phase holding `episodes_at`, per
  target of `method`."""
  rows = []
  for r in results:
    if r['method'] != method or not r.get('selection'):
      continue
    # The sources on the goal nearest the target's (Sec. IV-B): G1 for g,
    # G1 and G4 for g', which lies between them.
    right = results_lib.right_sources(r['target'], list(r['selection']))
    phase = min(results_lib.NUM_PHASES - 1,
                episodes_at * results_lib.NUM_PHASES // r['episodes'])
    share = sum(r['selection'][s][phase] for s in right)
    rows.append({'target': r['target'], 'right_sources': list(right),
                 'phase': phase, 'share': share,
                 'verdict': 'reproduced' if share > 0.5 else
                            'not reproduced'})
  return rows


def markdown(rows, groups, selection_rows, cells, paired=True):
  """The claims, their groups, the selection, and the cell-by-cell table."""
  lines = ['| claim | table | phase | method | paper | ours [95% CI] | '
           'verdict |', '|---|---|---|---|---:|---:|---|']
  for r in rows:
    lines.append(f'| {r["claim"]} | {r["table"]} | {r["phase"]} | '
                 f'{r["method"]} | {r["paper"]:+.2f} | {r["difference"]:+.3f} '
                 f'[{r["ci95"][0]:+.3f}, {r["ci95"][1]:+.3f}] | '
                 f'{r["verdict"]} |')
  lines += ['', '| claim | table | verdict |', '|---|---|---|']
  lines += [f'| {c} | {t} | {v} |' for (c, t), v in groups.items()]
  if selection_rows:
    lines += ['', f'Source selection ({SELECTION_METHOD}; share of the right '
              'sources in the phase holding episode 500):', '',
              '| target | right sources | share | verdict |',
              '|---|---|---:|---|']
    lines += [f'| {s["target"]} | {", ".join(s["right_sources"])} | '
              f'{s["share"]:.2f} | {s["verdict"]} |' for s in selection_rows]
  lines += ['', effects.markdown(cells, paired)]
  return '\n'.join(lines)


def claims_of(inputs, paired=True):
  """(markdown, json data) of the claims judged on `inputs`.

  Raises:
    ValueError: for inputs that are not reports, that hold no table's four
      targets, or, `paired`, whose paired runs' seeds differ.
  """
  results = [r for path in inputs_lib.resolve_inputs(inputs)
             for r in inputs_lib.load_input(path)[1]]
  protocols = sorted({str(r.get('protocol')) for r in results})
  _, missing = tables_present(results)
  rows = judge(results, paired)
  cells = effects.cells(results, paired)
  chosen = selection(results)
  # A table left out is said, so that a forgotten experiment is not read
  # as a table with nothing to report.
  left_out = ''.join(f'Table {t} is not judged: no PPO runs for '
                     f'{", ".join(m)}.\n\n' for t, m in missing.items())
  held = {r['method'] for r in results}
  for claim, methods, _, _, network in NETWORK_CLAIMS:
    absent = [m for m in (names.with_network(b, network) for b in methods)
              if m not in held]
    if absent:
      # Said, so that a claim the inputs cannot judge is not read as one
      # that holds nothing.
      tier = ('paper' if protocols in ([], ['paper'])
              else f'paper,{protocols[0]}')
      left_out += (f'"{claim}" is not judged: no {", ".join(absent)} runs '
                   f'(python -m launch.run --config=configs/tier.py:{tier} '
                   f'--config.methods={",".join(absent)}).\n\n')
  text = (f'Protocol: {", ".join(protocols)}; bootstrap: '
          f'{"paired" if paired else "unpaired"}.\n\n' + left_out
          + markdown(rows, group_verdicts(rows), chosen, cells, paired))
  return text, {'protocols': protocols, 'paired': paired, 'claims': rows,
                'selection': chosen, 'cells': cells}


def shipped_inputs():
  """{protocol: [ref: names of its four experiments]} for every protocol
  whose reference scores are shipped."""
  experiments = dict.fromkeys(e for t in baselines.paper_tables().values()
                              for e in t['experiments'])
  out = {}
  for protocol in ('paper', 'gae', 'authors'):
    paths = []
    for experiment in experiments:
      try:
        path = inputs_lib.reference_path(experiment, protocol)
      except ValueError:
        break
      with open(path) as f:
        if {r.get('protocol') for r in json.load(f)['results']} != {protocol}:
          break
      paths.append(path)
    else:
      out[protocol] = paths
  return out

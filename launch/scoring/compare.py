"""Comparisons: verdicts of one input's methods against another's, and the
paper's Tables III and IV from results.

A verdict compares two methods on one target in one phase: the difference
of their success IQMs with a 95% bootstrap interval (`stats.iqm_difference`)
and a word (`stats.verdict`). Runs made with another episode budget, time
limit or protocol are refused, with the command that makes a like-for-like
comparison.
"""

import collections
import shlex

import numpy as np

import baselines
from launch.scoring import names
from launch.scoring import results as results_lib
from launch.scoring import stats

NUM_PHASES = results_lib.NUM_PHASES
_SETTINGS = (('episodes', 'episode budget'), ('time_limit', 'time limit'),
             ('protocol', 'protocol'), ('budget_unit', 'budget unit'))


def settings_difference(a, b):
  """The first setting, (key, what), that both entries record and on which
  their runs differ (another budget, time limit, protocol or budget unit:
  their difference says nothing); None where there is none."""
  return next(((key, what) for key, what in _SETTINGS
               if a.get(key) is not None and b.get(key) is not None
               and a[key] != b[key]), None)


class Mismatch(ValueError):
  """Two methods run with other settings: their difference says nothing."""


def like_for_like(command, workdir, methods=(), num_seeds=None):
  """The command that trains PPO beside the runs of `workdir`, with their
  settings and into the same workdir, and the report that then judges
  them against it; or a template where the command is not known.

  The same workdir: PPO runs it already holds at those settings are reused
  (a sweep skips done runs), and `launch.report WORKDIR` then gives each
  method's verdict against its own PPO. At least `stats.MIN_RUNS` runs a
  side, the fewest a verdict takes.

  Args:
    command: the recorded launcher command (with its environment prefix),
      or None.
    workdir: the workdir of the runs to compare.
    methods: their methods (`--config.methods` keeps them, with PPO).
    num_seeds: their number of runs (raised to `stats.MIN_RUNS`).
  """
  workdir = workdir.rstrip('/') or workdir
  words = shlex.split(command) if command else []
  # The MLP's PPO by a name that stays the MLP's under the command's own
  # `--config.ppo.architecture` (which would make a bare `ppo` PPO on that
  # network), and PPO on each method's network beside it: a plugged-in
  # network is judged against both, never against itself.
  network = next((w.partition('=')[2] for w in reversed(words)
                  if w.startswith('--config.ppo.architecture=')), '')
  mlp_ppo = ('ppo' if network in ('', names.DEFAULT_NETWORK)
             else f'ppo{names.SEPARATOR}{names.DEFAULT_NETWORK}')
  own = [m for m in dict.fromkeys(methods) if m != 'ppo']
  ppos = dict.fromkeys(names.same_network_ppo(m) for m in own)
  methods = own + [p for p in ppos if p not in own and p != 'ppo'] + [
      mlp_ppo]
  runs = max(num_seeds or stats.MIN_RUNS, stats.MIN_RUNS)
  extra = [f'--config.methods={",".join(methods)}',
           f'--config.num_seeds={runs}', f'--workdir={workdir}']
  if not command:
    train = ' '.join(['python -m launch.run --config=<your config>'] + extra)
  else:
    # The environment prefix stays as written: VAR=value words are kept.
    keep = [w for w in words if not w.startswith((
        '--config.methods=', '--config.num_seeds=', '--workdir='))]
    train = shlex.join(keep + extra)
  return f'{train}, then python -m launch.report {workdir}'


def like_pairs(mine, ref):
  """Whether the comparison of `mine` with `ref` is like for like: the
  same method in the reference, or the reference's PPO on the network
  `mine` trains."""
  own, theirs = mine.split(' [')[0], ref.split(' [')[0]
  return theirs in (own, names.same_network_ppo(own))


def verdicts(results, own_label, reference_labels, phase=NUM_PHASES - 1,
             all_pairs=False):
  """The first input's methods against the reference methods, per target:
  each against the same method and against PPO on its network (`all_pairs`:
  against every reference method).

  The difference of success IQMs in `phase` (0-4; default the final one),
  own minus reference, with a 95% bootstrap interval
  (`stats.iqm_difference`) and a word (`stats.verdict`).

  Raises:
    Mismatch: where a reference was run with another episode budget, time
      limit or protocol than the method it is compared with.
    ValueError: where a reference lacks per-run scores.
  """
  rows = []
  unpaired = False  # Targets both hold, but no like-for-like pair.
  by_target = collections.defaultdict(list)
  for r in results:
    by_target[r['target']].append(r)
  for target, entries in by_target.items():
    own = [r for r in entries if r['label'] == own_label]
    # PPO first: a refusal then names the comparison that matters.
    refs = sorted((r for r in entries if r['label'] in reference_labels),
                  key=lambda r: r['method'].split(' [')[0] != 'ppo')
    for mine in own:
      for ref in refs:
        if not (all_pairs or like_pairs(mine['method'], ref['method'])):
          unpaired = True
          continue
        differ = settings_difference(mine, ref)
        if differ:
          key, what = differ
          raise Mismatch(
              f'cannot compare {mine["method"]} with {ref["method"]} on '
              f'{target}: {what} {mine[key]} vs {ref[key]}; compare runs '
              'made with the same settings')
        a = results_lib.phase_scores(mine, phase)
        b = results_lib.phase_scores(ref, phase)
        if a is None or b is None:
          raise ValueError(
              f'{ref["method"]} on {target} has no per-run scores (a report '
              'of an older version); regenerate it with python -m '
              'launch.report.')
        diff, lo, hi = stats.iqm_difference(a, b)
        rows.append({'target': target, 'phase': (phase + 1) * 20,
                     'method': mine['method'],
                     'reference': ref['method'], 'difference': diff,
                     'ci95': [lo, hi],
                     'verdict': stats.verdict(lo, hi, len(a), len(b))})
  if not rows and unpaired:
    raise ValueError(f'no method of {own_label} has its like in '
                     f'{", ".join(sorted(reference_labels))} (the same '
                     'method, or PPO on its network); --all_pairs compares '
                     'every pair.')
  if not rows:
    raise ValueError(f'{own_label} and {", ".join(sorted(reference_labels))} '
                     'share no target; compare runs of the same targets.')
  return rows


def ppo_verdicts(results, phase=NUM_PHASES - 1):
  """Each method of one input against that input's PPO, per target: the
  rows of `verdicts`, for the targets where PPO ran with the same
  settings (others are skipped: one input mixes no settings as a rule)."""
  rows = []
  by_target = collections.defaultdict(list)
  for r in results:
    by_target[r['target']].append(r)
  for target, entries in by_target.items():
    ppo = next((r for r in entries if r['method'] == 'ppo'), None)
    if ppo is None:
      continue
    b = results_lib.phase_scores(ppo, phase)
    for mine in entries:
      if mine is ppo or settings_difference(mine, ppo):
        continue
      a = results_lib.phase_scores(mine, phase)
      if a is None or b is None:
        continue
      diff, lo, hi = stats.iqm_difference(a, b)
      rows.append({'target': target, 'phase': (phase + 1) * 20,
                   'method': mine['method'], 'reference': 'ppo',
                   'difference': diff, 'ci95': [lo, hi],
                   'verdict': stats.verdict(lo, hi, len(a), len(b))})
  return rows


VERDICT_METHOD = (
    'Verdict: per target, the difference of success IQMs in one phase (each '
    'run\'s mean success over that fifth of its episodes, by default the '
    'last, `--phase`; the method minus the reference), with a 95% percentile '
    'bootstrap interval '
    '(2000 resamples, each drawing both methods\' runs with replacement, '
    'independently); "better" or "worse" where the interval excludes 0, '
    'otherwise "no difference at N vs M runs"; no verdict below 5 runs on '
    'either side.')


def verdict_markdown(rows):
  phase = rows[0]['phase'] if rows else 100
  lines = [f'## Verdict (success in the {phase}% phase)', '',
           '| target | method | reference | difference '
           '[95% CI] | verdict |', '|---|---|---|---:|---|']
  for v in rows:
    lines.append(f'| {v["target"]} | {v["method"]} | {v["reference"]} | '
                 f'{v["difference"]:+.2f} [{v["ci95"][0]:+.2f}, '
                 f'{v["ci95"][1]:+.2f}] | {v["verdict"]} |')
  return lines + ['', VERDICT_METHOD, '']


def paper_table(results, table):
  """The paper's Table III or IV from our results, beside the paper's cells.

  The paper averages each phase's reward and success over four tasks
  (Table III: reacher3 and reacher4 with g and g'; Table IV: insert3 and
  insert4); so does this, with equal weight per task, over the methods that
  ran on all four.

  Args:
    results: `report.json` entries covering the table's four targets.
    table: 'III' or 'IV'.

  Returns:
    {method: {'reward'|'success': {'ours', 'paper', 'diff'}: [5]}}, for the
    methods the paper reports.

  Raises:
    ValueError: for an unknown table, or when no method ran on all four
      targets (naming those missing).
  """
  tables = baselines.paper_tables()
  if table not in tables:
    raise ValueError(f'Unknown paper table {table!r}; valid: '
                     f'{", ".join(tables)}.')
  spec = tables[table]
  by_method = collections.defaultdict(dict)
  for r in results:
    if r['target'] in spec['targets']:
      by_method[r['method'].split(' [')[0]][r['target']] = r
  rows = {}
  for method, paper in spec['rows'].items():
    entries = by_method.get(method, {})
    if len(entries) < len(spec['targets']):
      continue
    row = {}
    for key in ('reward', 'success'):
      ours = np.mean([entries[t]['phases'][key] for t in spec['targets']],
                     axis=0)
      row[key] = {'ours': ours.round(4).tolist(), 'paper': paper[key],
                  'diff': (ours - np.asarray(paper[key])).round(4).tolist()}
    rows[method] = row
  if not rows:
    found = sorted({r['target'] for r in results})
    raise ValueError(f'Table {table} needs every method on '
                     f'{", ".join(spec["targets"])}; the inputs hold '
                     f'{", ".join(found) or "no runs"}.')
  return rows


def paper_table_markdown(rows, table):
  """The table in the paper's format: ours (paper, difference) per cell."""
  pct = ' | '.join(f'{p}%' for p in (20, 40, 60, 80, 100))
  lines = [f'Table {table} (paper\'s layout; each cell: ours (paper, ours - '
           'paper), averaged over the four tasks)', '',
           f'| method | reward: {pct} | success: {pct} |',
           '|---|' + '---:|' * 10]
  for method, row in rows.items():
    cells = []
    for key, fmt in (('reward', '.1f'), ('success', '.2f')):
      for o, p, d in zip(row[key]['ours'], row[key]['paper'],
                         row[key]['diff'], strict=True):
        cells.append(f'{o:{fmt}} ({p:{fmt}}, {d:+{fmt}})')
    lines.append(f'| {method} | ' + ' | '.join(cells) + ' |')
  return '\n'.join(lines) + '\n'

"""Every method ranked per tier, with intervals: the suite's leaderboard.

    python -m launch.leaderboard REPORTS_OR_WORKDIRS... [--out=DIR]
    python -m launch.leaderboard --references [WORKDIR...] [--out=DIR]

Inputs are reports (`report.json`, `ref:NAME`) or workdirs; `--references`
adds the shipped reference scores of the default protocol (both tiers), so
a user's own workdir joins the table as one more row. A tier is the set of
targets a table is over: the paper's eight (Tables III and IV) or, for
other targets, the experiment that ran them (the ladder's four). Within a
tier and protocol, every method that ran on all of the tier's targets is
ranked by its final-phase success IQM averaged over the targets (each
target's IQM over its runs, `stats.mean_iqm`, with a stratified-bootstrap
95% interval); the 40% phase stands beside it. Methods whose intervals do
not overlap fall in different groups (walking down the ranking, a method
whose interval overlaps none of the current group's intervals opens the
next group). Also: the probability of
improvement of every method over every other (rliable's P(X > Y), with
intervals, `stats.probability_of_improvement`) and performance profiles
(the fraction of runs above each final-success level). Methods of a
workdir are labelled `method [workdir]`. Writes `leaderboard.md`, `.json`
and `.png` into `--out` (default `.`).
"""

import collections
import json
import os

from absl import app
from absl import flags
import numpy as np

import baselines
from hetero_suite import atomic
from launch import plots
from launch import results as results_lib
from launch import stats

PAPER_TIER = 'paper'
PHASES = {'final': 4, '40%': 1}
THRESHOLDS = np.linspace(0.0, 1.0, 21)


def paper_targets():
  return tuple(t for table in baselines.paper_tables().values()
               for t in table['targets'])


def gather(inputs):
  """{(tier, protocol): {method: {target: entry}}} of the inputs."""
  paper = set(paper_targets())
  out = collections.defaultdict(lambda: collections.defaultdict(dict))
  paths = results_lib.resolve_inputs(inputs)
  names = results_lib.labels(paths) if len(paths) > 1 else [None]
  for path, label in zip(paths, names, strict=True):
    experiment, entries, _, _ = results_lib.load_input(path)
    for r in entries:
      tier = PAPER_TIER if r['target'] in paper else experiment
      method = (f'{r["method"]} [{label}]' if os.path.isdir(path)
                else r['method'])
      out[(tier, str(r.get('protocol')))][method][r['target']] = r
  return out


def _scores(by_target, targets, phase):
  return [results_lib.phase_scores(by_target[t], phase) for t in targets]


def rank(methods, targets):
  """Rows {method, final: [iqm, lo, hi], '40%': [...], group, runs} of the
  methods that ran on every target, best first; and the incomplete ones."""
  complete = {m: e for m, e in methods.items() if set(targets) <= set(e)}
  rows = []
  for method, by_target in complete.items():
    row = {'method': method, 'targets': len(targets),
           'runs': int(sum(by_target[t]['num_seeds'] for t in targets))}
    for name, phase in PHASES.items():
      row[name] = list(stats.mean_iqm(_scores(by_target, targets, phase)))
    rows.append(row)
  rows.sort(key=lambda r: -r['final'][0])
  # Single linkage down the ranking: a method whose interval overlaps no
  # interval of the current group's methods opens the next group.
  group, floor = 0, None
  for row in rows:
    if floor is not None and row['final'][2] < floor:
      group, floor = group + 1, None
    floor = row['final'][1] if floor is None else min(floor, row['final'][1])
    row['group'] = group + 1
  incomplete = {m: sorted(e) for m, e in methods.items() if m not in complete}
  return rows, incomplete


def improvement_matrix(methods, order, targets):
  """{x: {y: [P(x > y), lo, hi]}} of final success, for x != y."""
  final = {m: _scores(methods[m], targets, PHASES['final']) for m in order}
  return {x: {y: list(stats.probability_of_improvement(final[x], final[y]))
              for y in order if y != x} for x in order}


def build(inputs):
  """The leaderboard's data: one entry per (tier, protocol)."""
  boards = []
  for (tier, protocol), methods in sorted(gather(inputs).items()):
    targets = sorted({t for e in methods.values() for t in e})
    if tier == PAPER_TIER:
      targets = list(paper_targets())
    rows, incomplete = rank(methods, targets)
    order = [r['method'] for r in rows]
    boards.append({
        'tier': tier, 'protocol': protocol, 'targets': targets, 'rows': rows,
        'incomplete': incomplete,
        'groups': max([r['group'] for r in rows], default=0),
        'improvement': improvement_matrix(methods, order, targets),
        'profiles': {m: stats.performance_profile(
            _scores(methods[m], targets, PHASES['final']), THRESHOLDS
        ).round(4).tolist() for m in order},
        'thresholds': THRESHOLDS.round(4).tolist()})
  if not any(b['rows'] for b in boards):
    raise ValueError('No method ran on every target of a tier; give the '
                     'reports of all its experiments (e.g. --references).')
  return boards


def _cell(v):
  return f'{v[0]:.2f} [{v[1]:.2f}, {v[2]:.2f}]'


def markdown(boards):
  lines = ['# Leaderboard', '']
  for b in boards:
    if not b['rows']:
      continue
    lines += [f'## {b["tier"]} tier, {b["protocol"]} protocol', '',
              f'{len(b["targets"])} targets: {", ".join(b["targets"])}. '
              f'{b["groups"]} groups whose intervals do not overlap.', '',
              '| rank | group | method | final success IQM [95% CI] | '
              '40% phase [95% CI] | runs |', '|---:|---:|---|---|---|---:|']
    for k, r in enumerate(b['rows'], 1):
      lines.append(f'| {k} | {r["group"]} | {r["method"]} | '
                   f'{_cell(r["final"])} | {_cell(r["40%"])} | {r["runs"]} |')
    for method, have in b['incomplete'].items():
      lines.append(f'| - | - | {method} (on {len(have)} of '
                   f'{len(b["targets"])} targets: not ranked) | | | |')
    order = [r['method'] for r in b['rows']]
    lines += ['', 'Probability of improvement, P(row > column) of final '
              'success [95% CI]:', '',
              '| | ' + ' | '.join(order) + ' |', '|---|' + '---|' * len(order)]
    for x in order:
      cells = ['-' if x == y else _cell(b['improvement'][x][y])
               for y in order]
      lines.append(f'| {x} | ' + ' | '.join(cells) + ' |')
    lines.append('')
  lines += ['Final success: each run\'s mean success over the last fifth of '
            'its episodes; per target the IQM over runs, averaged over the '
            'tier\'s targets, with a 95% stratified bootstrap interval (2000 '
            'resamples within each target). P(X > Y): the chance that a run '
            'of X beats a run of Y on a target (ties half), averaged over '
            'targets (rliable). Made by python -m launch.leaderboard.', '']
  return '\n'.join(lines)


def plot(boards, path):
  """Performance profiles, one panel per ranked tier."""
  plt = plots.pyplot()
  shown = [b for b in boards if b['rows']]
  fig, axes = plt.subplots(1, len(shown), figsize=(5.2 * len(shown), 3.6),
                           squeeze=False)
  for ax, b in zip(axes[0], shown, strict=True):
    for method, profile in b['profiles'].items():
      ax.plot(b['thresholds'], profile, label=method,
              color='black' if method == 'ppo' else None,
              linestyle='--' if method == 'ppo' else '-')
    ax.set_title(f'{b["tier"]} tier ({b["protocol"]})', fontsize=10)
    ax.set_xlabel('final success level tau')
    ax.set_ylabel('fraction of runs above tau')
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=7, frameon=False)
  fig.tight_layout()
  plots.save(fig, path)


def main(argv):
  inputs = list(argv[1:])
  if flags.FLAGS.references:
    names = set(results_lib.reference_names())
    experiments = dict.fromkeys(e for t in baselines.paper_tables().values()
                                for e in t['experiments'])
    # Short names: the protocol of the first workdir given, else the
    # default one (`results.resolve_inputs`).
    inputs += [f'ref:{e}' for e in experiments]
    if 'ladder' in names:
      inputs.append('ref:ladder')
  if not inputs:
    raise SystemExit('error: give reports or workdirs, or --references.')
  try:
    boards = build(inputs)
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  out = flags.FLAGS.out
  os.makedirs(out, exist_ok=True)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.json'), 'w') as f:
    json.dump({'boards': boards}, f, indent=1)
  text = markdown(boards)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.md'), 'w') as f:
    f.write(text)
  plot(boards, os.path.join(out, 'leaderboard.png'))
  print(text)


if __name__ == '__main__':
  flags.DEFINE_string('out', '.', 'Where leaderboard.md, .json and .png go.')
  flags.DEFINE_bool('references', False, 'Add the shipped reference scores '
                    'of the default protocol, both tiers.')
  app.run(main)

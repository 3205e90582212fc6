"""Reports of finished sweeps: the paper's tables, IQM with CIs, and plots.

    python -m launch.report WORKDIR                       # report.md
    python -m launch.report WORKDIR baselines/scores/insert4.json   # comparison.md

Each input is a sweep's workdir or a `report.json` (such as the reference
scores in `baselines/scores/`). One input gives its report; several give a
comparison, each method labelled with its input (`--names`, default the
input paths), with a verdict of the first input's methods against every
other input's (`verdicts`). Writes into `--out` (default: the first
workdir), as `report.*` for one input and `comparison.*` for several (so a
comparison never overwrites a sweep's own report):
- `report.md`: per target, the paper's Tables III/IV format (averaged reward
  and success in five phases, 20/40/60/80/100% of training) and the
  final-phase success as an interquartile mean with a 95% stratified
  bootstrap interval (`launch.stats`);
- `report.json`: the same, machine-readable (see `build_results`);
- `curves.png`: averaged reward and success against learning episode, one
  line per method, with a 95% band over runs (the paper's Figs. 8-22);
- `selection.png`: for transfer methods, the share of updates (APGT) or
  option choices (PTF) that picked each source per episode (the paper's Figs. 13, 15, ..., 23).
"""

import collections
import glob
import json
import os

from absl import app
from absl import flags
import numpy as np

import baselines
from hetero_suite import atomic
from launch import stats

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
  return merged


def phase_means(x):
  """Means over runs and episodes in five equal phases of training: [5]."""
  return [float(np.mean(p)) for p in np.array_split(x, NUM_PHASES, axis=1)]


def _selection_counts(records, num_sources, episodes, bins):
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
  counts = _selection_counts(records, len(sources), episodes, NUM_PHASES)
  if not counts.any():
    return None
  shares = counts / np.maximum(counts.sum(1, keepdims=True), 1)
  return {src: shares[:, i].round(4).tolist()
          for i, src in enumerate(sources)}


def build_results(groups, time_limit=None, protocol=None):
  """The `results` entries of report.json, one per (target, method)."""
  results = []
  for (target, method), g in sorted(groups.items()):
    final = np.array_split(g['success'], NUM_PHASES, axis=1)[-1].mean(1)
    entry = {
        'target': target,
        'method': method,
        'num_seeds': len(g['seeds']),
        'episodes': g['episodes'],
        'time_limit': time_limit,
        'protocol': protocol,
        'env_steps': int(g['env_steps']),
        'phases': {'reward': phase_means(g['returns']),
                   'success': phase_means(g['success']),
                   # Each run's mean success in each phase, [runs][5].
                   'success_per_run': np.stack([
                       p.mean(1) for p in np.array_split(
                           g['success'], NUM_PHASES, axis=1)], 1
                   ).round(6).tolist()},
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
    }
    results.append(entry)
  return results


def load_input(path):
  """(experiment name, results, curves, selection) of one input.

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
        selection[(target, method)] = _per_episode_selection(g)
    results = build_results(groups, time_limit=config.get('time_limit'),
                            protocol=config.get('protocol', 'gae'))
    return config.get('name', path), results, curves, selection
  try:
    with open(path) as f:
      data = json.load(f)
    return data['experiment'], list(data['results']), {}, {}
  except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
    raise ValueError(f'{path} is neither a workdir nor a report.json (a '
                     'report.json has "experiment" and "results").'
                     ) from None


def _labels(inputs, names):
  if names:
    if len(names) != len(inputs):
      raise ValueError(f'--names gives {len(names)} names for {len(inputs)} '
                       'inputs.')
    labels = list(names)
  else:
    labels = [os.path.normpath(p) for p in inputs]
    labels = [lbl[:-5] if lbl.endswith('.json') else lbl for lbl in labels]
  if len(set(labels)) != len(labels):
    raise ValueError(f'Inputs need distinct labels, got {labels}; give '
                     '--names.')
  return labels


def _phase_scores(entry, phase):
  """Per-run success in `phase` (0-4); None for a report without them."""
  if phase == NUM_PHASES - 1 and 'per_run' in entry['final_success']:
    return entry['final_success']['per_run']
  per_run = entry['phases'].get('success_per_run')
  return None if per_run is None else [run[phase] for run in per_run]


def verdicts(results, own_label, reference_labels, phase=NUM_PHASES - 1):
  """The first input's methods against every reference method, per target.

  The difference of success IQMs in `phase` (0-4; default the final one),
  own minus reference, with a 95% bootstrap interval
  (`stats.iqm_difference`) and a word (`stats.verdict`).

  Raises:
    ValueError: where a reference lacks per-run scores, or was run with
      another episode budget or time limit than the method it is compared
      with.
  """
  rows = []
  by_target = collections.defaultdict(list)
  for r in results:
    by_target[r['target']].append(r)
  for target, entries in by_target.items():
    own = [r for r in entries if r['label'] == own_label]
    refs = [r for r in entries if r['label'] in reference_labels]
    for mine in own:
      for ref in refs:
        for key, what in (('episodes', 'episode budget'),
                          ('time_limit', 'time limit'),
                          ('protocol', 'protocol')):
          if (mine.get(key) is not None and ref.get(key) is not None
              and mine[key] != ref[key]):
            raise ValueError(
                f'cannot compare {mine["method"]} with {ref["method"]} on '
                f'{target}: {what} {mine[key]} vs {ref[key]}; compare runs '
                'made with the same settings.')
        a, b = _phase_scores(mine, phase), _phase_scores(ref, phase)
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
  if not rows:
    raise ValueError(f'{own_label} and {", ".join(sorted(reference_labels))} '
                     'share no target; compare runs of the same targets.')
  return rows


VERDICT_METHOD = (
    'Verdict: per target, the difference of success IQMs in one phase (each '
    'run\'s mean success over that fifth of its episodes, by default the '
    'last, `--phase`; the first input minus the reference), with a 95% percentile bootstrap interval '
    '(2000 resamples, each drawing both methods\' runs with replacement, '
    'independently); "better" or "worse" where the interval excludes 0, '
    'otherwise "no difference at N vs M runs"; no verdict below 5 runs on '
    'either side.')


def _verdict_markdown(rows):
  phase = rows[0]['phase'] if rows else 100
  lines = [f'## Verdict (success in the {phase}% phase)', '',
           '| target | method | reference | difference '
           '[95% CI] | verdict |', '|---|---|---|---:|---|']
  for v in rows:
    lines.append(f'| {v["target"]} | {v["method"]} | {v["reference"]} | '
                 f'{v["difference"]:+.2f} [{v["ci95"][0]:+.2f}, '
                 f'{v["ci95"][1]:+.2f}] | {v["verdict"]} |')
  return lines + ['', VERDICT_METHOD, '']


PAPER_TABLES = baselines.PAPER_TABLES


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
  with open(PAPER_TABLES) as f:
    tables = json.load(f)['tables']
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


def _markdown(experiment, results):
  lines = [f'# {experiment}', '']
  protocols_used = sorted({str(r['protocol']) for r in results
                           if r.get('protocol')})
  if protocols_used:
    lines += [f'Protocol: {", ".join(protocols_used)} (configs/protocols.py).',
              '']
  by_target = collections.defaultdict(list)
  for r in results:
    by_target[r['target']].append(r)
  pct = ' | '.join(f'{p}%' for p in (20, 40, 60, 80, 100))
  for target, rows in by_target.items():
    lines += [f'## {target}', '',
              f'| method | reward: {pct} | success: {pct} | final success '
              'IQM [95% CI] | runs | env steps |',
              '|---|' + '---:|' * 10 + '---|---:|---:|']
    for r in rows:
      reward = ' | '.join(f'{v:.2f}' for v in r['phases']['reward'])
      success = ' | '.join(f'{v:.2f}' for v in r['phases']['success'])
      f = r['final_success']
      lines.append(f'| {r["method"]} | {reward} | {success} | {f["iqm"]:.2f} '
                   f'[{f["ci95"][0]:.2f}, {f["ci95"][1]:.2f}] | '
                   f'{r["num_seeds"]} | {r["env_steps"]:,} |')
    for r in rows:
      if r.get('selection'):
        lines += ['', f'Source selection of {r["method"]} (share per '
                  'phase):', '', '| source | ' + pct + ' |',
                  '|---|' + '---:|' * 5]
        for src, shares in r['selection'].items():
          lines.append(f'| {src} | ' + ' | '.join(f'{v:.2f}' for v in shares)
                       + ' |')
    lines.append('')
  lines += ['Phases split each run\'s learning episodes into five equal parts;'
            ' a phase\'s value is the mean over its episodes and the runs. '
            'The final success is each run\'s mean success in the last phase;'
            ' IQM and its 95% stratified-bootstrap interval over runs follow '
            'rliable (2000 resamples).', '']
  return '\n'.join(lines)


def _smooth(x, window):
  if window <= 1:
    return x
  kernel = np.ones(window) / window
  padded = np.pad(x, ((0, 0), (window - 1, 0)), mode='edge')
  return np.apply_along_axis(lambda r: np.convolve(r, kernel, 'valid'), 1,
                             padded)


def plot_curves(curves, path):
  """curves: {target: {method: (returns [R, E], success [R, E])}}."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use('Agg')
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  targets = sorted(curves)
  fig, axes = plt.subplots(len(targets), 2, figsize=(10, 3.2 * len(targets)),
                           squeeze=False)
  for row, target in enumerate(targets):
    for method, (returns, success) in sorted(curves[target].items()):
      for col, data in enumerate((returns, success)):
        window = max(1, data.shape[1] // 50)
        smooth = _smooth(np.asarray(data, dtype=float), window)
        mean = smooth.mean(0)
        half = 1.96 * smooth.std(0) / np.sqrt(max(1, smooth.shape[0]))
        x = np.arange(1, smooth.shape[1] + 1)
        ax = axes[row, col]
        ax.plot(x, mean, label=method)
        ax.fill_between(x, mean - half, mean + half, alpha=0.2)
    axes[row, 0].set_ylabel(f'{target}\naveraged reward')
    axes[row, 1].set_ylabel('averaged success rate')
    for ax in axes[row]:
      ax.set_xlabel('learning episode')
    axes[row, 1].legend(fontsize=8)
  fig.tight_layout()
  with atomic.atomic_open(path, 'wb') as f:
    fig.savefig(f, format='png', dpi=90)
  plt.close(fig)


def plot_selection(selection, path):
  """selection: {(target, method): (sources, shares [E, S])}."""
  import matplotlib  # pylint: disable=import-outside-toplevel
  matplotlib.use('Agg')
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  keys = sorted(selection)
  fig, axes = plt.subplots(len(keys), 1, figsize=(8, 2.6 * len(keys)),
                           squeeze=False)
  for ax, key in zip(axes[:, 0], keys, strict=True):
    sources, shares = selection[key]
    x = np.arange(1, shares.shape[0] + 1)
    ax.stackplot(x, shares.T, labels=sources)
    ax.set_title(f'{key[0]}: {key[1]}', fontsize=9)
    ax.set_xlabel('learning episode')
    ax.set_ylabel('selection share')
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7, loc='upper right')
  fig.tight_layout()
  with atomic.atomic_open(path, 'wb') as f:
    fig.savefig(f, format='png', dpi=90)
  plt.close(fig)


def _per_episode_selection(g):
  """Shares [E, S] of source choices per learning episode, over runs."""
  episodes = g['episodes']
  counts = _selection_counts(g['records'], len(g['sources']), episodes,
                             episodes)
  # Carry the last choice forward over episodes without an update.
  for e in range(1, episodes):
    if not counts[e].any():
      counts[e] = counts[e - 1]
  return g['sources'], counts / np.maximum(counts.sum(1, keepdims=True), 1)


def load_sweeps(path):
  """The launches that trained a workdir's runs (`sweeps.jsonl`), or []."""
  path = os.path.join(path, 'sweeps.jsonl')
  if not os.path.isfile(path):
    return []
  with open(path) as f:
    return [json.loads(line) for line in f if line.strip()]


def _provenance_markdown(results, sweeps):
  commits = sorted({c for r in results for c in r.get('commits', ())})
  commands = sorted({c for r in results for c in r.get('commands', ())})
  lines = []
  if commits or commands:
    lines += ['## Provenance', '']
    lines += [f'- command: `{c}`' for c in commands]
    if commits:
      lines.append(f'- code: {", ".join(commits)}')
    job_seconds = sum(r.get('wall_seconds', 0.0) for r in results)
    lines.append(f'- training time of the jobs, summed: {job_seconds:,.0f} s')
    for sw in sweeps:
      lines.append(f'- launch of {sw["started"]}: {sw["jobs"]} jobs '
                   f'({sw["runs"]} runs) in {sw["seconds"]:,.0f} s wall, '
                   f'{sw["launcher"]} launcher, code {sw["commit"]}')
    lines.append('')
  return '\n'.join(lines)


def write_report(inputs, out_dir, names=None, phase=NUM_PHASES - 1):
  """Writes the report of one input, or the comparison of several.

  One input: report.md, report.json, curves.png (and selection.png). Several:
  comparison.md, comparison.json, comparison_curves.png (and
  comparison_selection.png), with the verdicts of the first input's methods
  against the others'.

  Returns:
    The path of the markdown file.

  Raises:
    ValueError: for an input that is neither a workdir with runs nor a
      report.json, or runs that cannot be compared.
  """
  compare = len(inputs) > 1
  labels = _labels(inputs, names) if compare else [None]
  experiments, results, curves, selection = [], [], {}, {}
  for path, label in zip(inputs, labels, strict=True):
    name, entries, input_curves, input_selection = load_input(path)
    experiments.append(name)

    def shown(method, label=label):
      return method if label is None else f'{method} [{label}]'
    for r in entries:
      results.append(dict(r, method=shown(r['method']), label=label))
    for target, methods in input_curves.items():
      for method, curve in methods.items():
        curves.setdefault(target, {})[shown(method)] = curve
    for (target, method), shares in input_selection.items():
      selection[(target, shown(method))] = shares
  experiment = ' vs '.join(dict.fromkeys(experiments))
  stem = 'comparison' if compare else 'report'
  data = {'experiment': experiment, 'results': results}
  if compare:
    data['verdicts'] = verdicts(results, labels[0], set(labels[1:]), phase)
  else:
    for r in results:
      r.pop('label')
    data['sweeps'] = load_sweeps(inputs[0])
  os.makedirs(out_dir, exist_ok=True)
  with atomic.atomic_open(os.path.join(out_dir, stem + '.json'), 'w') as f:
    json.dump(data, f, indent=1)
  md_path = os.path.join(out_dir, stem + '.md')
  text = _markdown(experiment, results)
  if not compare:
    text += _provenance_markdown(results, data['sweeps'])
  if compare:
    text += '\n'.join(_verdict_markdown(data['verdicts']))
  prefix = 'comparison_' if compare else ''
  if curves:
    plot_curves(curves, os.path.join(out_dir, prefix + 'curves.png'))
    text += f'\n![learning curves]({prefix}curves.png)\n'
  if selection:
    plot_selection(selection, os.path.join(out_dir, prefix + 'selection.png'))
    text += f'\n![source selection]({prefix}selection.png)\n'
  with atomic.atomic_open(md_path, 'w') as f:
    f.write(text)
  return md_path


def export_sources(workdir, experiment, out_dir, command):
  """Saves each target's best PPO run as a source model into `out_dir`.

  `command` (the command line that trained them) goes into
  `out_dir/sources.json` with every model's measured success.
  """
  from agents.evaluate import evaluate, load_policy  # pylint: disable=import-outside-toplevel
  os.makedirs(out_dir, exist_ok=True)
  index_path = os.path.join(out_dir, 'sources.json')
  index = {}
  if os.path.exists(index_path):
    with open(index_path) as f:
      index = {r['task']: r for r in json.load(f)['sources']}
  for target in experiment.targets:
    best = None
    for path in sorted(glob.glob(os.path.join(
        workdir, 'checkpoints', target.replace('/', '_') + '__ppo__*.pt'))):
      agent, _ = load_policy(path)
      success, returns = evaluate(agent, target,
                                  time_limit=experiment.config.time_limit)
      k = int(np.argmax(success + 1e-6 * returns))
      if best is None or (success[k], returns[k]) > best[:2]:
        best = (success[k], returns[k], agent, k)
    if best is None:
      raise ValueError(f'No PPO checkpoint of {target} in {workdir}.')
    success, returns, agent, k = best
    file_name = target.replace('/', '_') + '.pt'
    agent.save(os.path.join(out_dir, file_name), seed_indices=[k])
    index[target] = {'task': target, 'file': file_name,
                     'seed': agent.seeds[k], 'eval_success': float(success),
                     'eval_return': float(returns),
                     'episodes': experiment.config.episodes}
    print(f'source {target}: seed {agent.seeds[k]}, deterministic success '
          f'{success:.2f} -> {os.path.join(out_dir, file_name)}')
  with atomic.atomic_open(index_path, 'w') as f:
    json.dump({'command': command,
               'sources': [index[t] for t in sorted(index)]}, f, indent=1)


def main(argv):
  inputs = argv[1:]
  if not inputs:
    raise SystemExit('error: give at least one workdir or report.json.')
  for path in inputs:
    if not (os.path.isdir(path) or os.path.isfile(path)):
      raise SystemExit(f'error: {path} is neither a workdir nor a file.')
  out = flags.FLAGS.out or next((p for p in inputs if os.path.isdir(p)), None)
  if out is None:
    raise SystemExit('error: give --out when no input is a workdir.')
  if flags.FLAGS.phase not in (20, 40, 60, 80, 100):
    raise SystemExit(f'error: --phase must be 20, 40, 60, 80 or 100, got '
                     f'{flags.FLAGS.phase}.')
  try:
    if flags.FLAGS.paper_table:
      results = [r for path in inputs for r in load_input(path)[1]]
      text = paper_table_markdown(
          paper_table(results, flags.FLAGS.paper_table),
          flags.FLAGS.paper_table)
      path = os.path.join(out, f'paper_table_{flags.FLAGS.paper_table}.md')
      os.makedirs(out, exist_ok=True)
      with atomic.atomic_open(path, 'w') as f:
        f.write(text)
      print(text + f'\n{path}')
      return
    print(write_report(inputs, out, flags.FLAGS.names,
                       flags.FLAGS.phase // 20 - 1))
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None


if __name__ == '__main__':
  flags.DEFINE_string('out', None, 'Output directory (default: the first '
                      'input that is a workdir).')
  flags.DEFINE_list('names', None, 'A label per input, in order (default: '
                    'the input paths).')
  flags.DEFINE_integer('phase', 100, 'The phase the verdicts compare: 20, 40, '
                       '60, 80 or 100 (% of training; default the final one).')
  flags.DEFINE_enum('paper_table', None, ['III', 'IV'], "Print the paper's "
                    'Table III (the inputs: reacher3 and reacher4) or IV '
                    '(insert3 and insert4) from the inputs, beside the '
                    "paper's values, into paper_table_<T>.md.")
  app.run(main)

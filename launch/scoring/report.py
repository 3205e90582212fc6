"""A sweep's report (`launch.report` writes it from the command line, and
`launch.sweep.driver` at a sweep's end): the paper's tables, IQM with CIs,
verdicts against PPO, provenance and plots."""

import collections
import glob
import json
import os

from hetero_suite import atomic
from launch.scoring import compare
from launch.scoring import inputs as inputs_lib
from launch.scoring import plots
from launch.scoring import report_metrics
from launch.scoring import results as results_lib
from launch.scoring import selection_plot
from launch.scoring import stats


NUM_PHASES = results_lib.NUM_PHASES


_PCT = ' | '.join(f'{p}%' for p in (20, 40, 60, 80, 100))


def _base(method):
  return method.split(' [')[0]


def _ppo_difference(entry, ppo):
  """`+0.05 [-0.01, +0.12]`: the final-phase IQM difference from PPO, or
  '-' where it is PPO itself or the runs were made with other settings."""
  if ppo is None or entry is ppo or compare.settings_difference(entry, ppo):
    return '-'
  a = results_lib.phase_scores(entry, NUM_PHASES - 1)
  b = results_lib.phase_scores(ppo, NUM_PHASES - 1)
  if a is None or b is None:
    return '-'
  diff, lo, hi = stats.iqm_difference(a, b)
  return f'{diff:+.2f} [{lo:+.2f}, {hi:+.2f}]'


def _target_markdown(target, rows):
  # PPO first: the baseline every other row is read against. In a
  # comparison, a method is measured against its own input's PPO if it has
  # one, else the first PPO.
  rows = sorted(rows, key=lambda r: _base(r['method']) != 'ppo')
  ppos = [r for r in rows if _base(r['method']) == 'ppo']
  lines = [f'## {target}', '',
           f'| method | reward: {_PCT} | success: {_PCT} | final success '
           'IQM [95% CI] | vs PPO [95% CI] | runs | env steps |',
           '|---|' + '---:|' * 10 + '---|---|---:|---:|']
  for r in rows:
    ppo = next((p for p in ppos if p.get('label') == r.get('label')),
               ppos[0] if ppos else None)
    reward = ' | '.join(f'{v:.2f}' for v in r['phases']['reward'])
    success = ' | '.join(f'{v:.2f}' for v in r['phases']['success'])
    f = r['final_success']
    lines.append(f'| {r["method"]} | {reward} | {success} | {f["iqm"]:.2f} '
                 f'[{f["ci95"][0]:.2f}, {f["ci95"][1]:.2f}] | '
                 f'{_ppo_difference(r, ppo)} | {r["num_seeds"]} | '
                 f'{r["env_steps"]:,} |')
  for r in rows:
    if r.get('selection'):
      # PTF picks an option per step; the others a source per update.
      what = ('Option choices' if _base(r['method']) == 'ptf'
              else 'Source selection')
      lines += ['', f'{what} of {r["method"]} (share per phase):', '',
                f'| source | {_PCT} |', '|---|' + '---:|' * 5]
      for src, shares in r['selection'].items():
        lines.append(f'| {src} | ' + ' | '.join(f'{v:.2f}' for v in shares)
                     + ' |')
  return lines + ['']


def markdown(experiment, results):
  """The report's markdown: a table per target, PPO first."""
  lines = [f'# {experiment}', '']
  protocols_used = sorted({str(r['protocol']) for r in results
                           if r.get('protocol')})
  if protocols_used:
    lines += [f'Protocol: {", ".join(protocols_used)} (configs/protocols.py).',
              '']
  by_target = collections.defaultdict(list)
  for r in results:
    by_target[r['target']].append(r)
  for target, rows in by_target.items():
    lines += _target_markdown(target, rows)
  lines += ['Phases split each run\'s learning episodes into five equal parts;'
            ' a phase\'s value is the mean over its episodes and the runs. '
            'The final success is each run\'s mean success in the last phase;'
            ' IQM and its 95% stratified-bootstrap interval over runs follow '
            'rliable (2000 resamples). "vs PPO" is the difference of final '
            'success IQMs from PPO\'s, with the verdicts\' bootstrap interval '
            '(launch/scoring/compare.py).', '']
  return '\n'.join(lines) + '\n'


def provenance_markdown(results, sweeps):
  """`## Provenance`: the commands, code and wall times behind the runs."""
  commits = sorted({c for r in results for c in r.get('commits', ())})
  commands = sorted({c for r in results for c in r.get('commands', ())})
  if not (commits or commands):
    return ''
  lines = ['## Provenance', '']
  lines += [f'- command: `{c}`' for c in commands]
  if commits:
    lines.append(f'- code: {", ".join(commits)}')
  job_seconds = sum(r.get('wall_seconds', 0.0) for r in results)
  lines.append(f'- training time of the jobs, summed: {job_seconds:,.0f} s')
  for sw in sweeps:
    # Lines written before launches recorded their end were of finished
    # ones.
    lines.append(f'- launch of {sw["started"]}: {sw["jobs"]} jobs '
                 f'({sw["runs"]} runs) in {sw["seconds"]:,.0f} s wall, '
                 f'{sw["launcher"]} launcher, code {sw["commit"]}, '
                 f'{sw.get("end", "done")}')
  if len(sweeps) > 1:
    ends = collections.Counter(sw.get('end', 'done') for sw in sweeps)
    lines.append(
        f'- launches, summed: {len(sweeps)} '
        f'({", ".join(f"{n} {e}" for e, n in sorted(ends.items()))}) in '
        f'{sum(sw["seconds"] for sw in sweeps):,.0f} s wall')
  return '\n'.join(lines) + '\n\n'


def _like_for_like(results, curves, selection, own_label):
  """The comparison's rows, curves and selections cut to the first input's
  methods and, of the others, those it is compared with: the same method
  and PPO on its network (`compare.like_pairs`)."""
  own = {(r['target'], r['method']) for r in results
         if r['label'] == own_label}

  def kept(target, method):
    return (target, method) in own or any(
        t == target and compare.like_pairs(m, method) for t, m in own)
  return ([r for r in results if kept(r['target'], r['method'])],
          {t: {m: c for m, c in methods.items() if kept(t, m)}
           for t, methods in curves.items()},
          {(t, m): s for (t, m), s in selection.items() if kept(t, m)})


def _evaluation(workdir):
  """The workdir's deterministic evaluation (`evaluation.json`, written by
  `launch.evaluate` or a sweep's `evaluation_episodes`), or None."""
  path = os.path.join(workdir, 'evaluation.json')
  if not os.path.isfile(path):
    return None
  with open(path) as f:
    return json.load(f)


def _evaluation_markdown(found):
  """`## Deterministic evaluation`: per target and method, the IQM of the
  runs' success with their mean action on fresh episodes."""
  if not found or not found.get('results'):
    return ''
  episodes = found.get('episodes') or found['results'][0].get('episodes')
  lines = ['## Deterministic evaluation', '',
           f"Each run's mean action on {episodes} fresh episodes of its "
           'target (seeded apart from training; `agents.evaluate`), the IQM '
           'over runs with its 95% stratified-bootstrap interval; the tables '
           'above are the learning episodes.', '',
           '| target | method | deterministic success IQM [95% CI] | runs |',
           '|---|---|---|---:|']
  for r in found['results']:
    lines.append(f'| {r["target"]} | {r["method"]} | {r["iqm"]:.2f} '
                 f'[{r["ci95"][0]:.2f}, {r["ci95"][1]:.2f}] | '
                 f'{len(r["success"])} |')
  return '\n'.join(lines) + '\n\n'


def _watch_markdown(workdir, out_dir):
  """`## Watch`: links to the GIFs `launch.watch` made in the workdir."""
  gifs = sorted(glob.glob(os.path.join(workdir, 'watch', '*.gif')))
  if not gifs:
    return ''
  lines = ['## Watch', '', 'Each run\'s deterministic policy beside PPO\'s '
           'of the same seed (`python -m launch.watch`):', '']
  for gif in gifs:
    name = os.path.basename(gif)[:-len('.gif')].replace('__', ' ')
    lines.append(f'- [{name}]({os.path.relpath(gif, out_dir)})')
  return '\n'.join(lines) + '\n\n'


def _verdicts(results, labels, phase, own_input, all_pairs=False):
  try:
    return compare.verdicts(results, labels[0], set(labels[1:]), phase,
                            all_pairs)
  except compare.Mismatch as err:
    own = [r for r in results if r['label'] == labels[0]]
    command = next((c for r in own for c in r.get('commands', ())), None)
    methods = [r['method'].split(' [')[0] for r in own]
    runs = max((r['num_seeds'] for r in own), default=None)
    raise ValueError(
        f'{err}. To judge it against PPO at its own settings run: '
        f'{compare.like_for_like(command, own_input, methods, runs)}'
    ) from None


def write_report(inputs, out_dir, names=None, phase=NUM_PHASES - 1,
                 threshold=None, partial=None, all_pairs=False):
  """Writes the report of one input, or the comparison of several.

  Beside the phases, each method's transfer metrics per target and its
  verdict against PPO on its network on each (`report_metrics`; the time
  to threshold at `threshold`, default each target's tier's).

  One input: report.md, report.json, curves.png (and selection.png). Several:
  comparison.md, comparison.json, comparison_curves.png (and
  comparison_selection.png), with the verdicts of the first input's methods
  against the others' (like for like: each against the same method and
  against PPO on its network; `all_pairs`: against every method). `partial`: a line saying that the sweep still runs
  (the driver's report as each job ends), shown at the top and kept in
  report.json; no figures are drawn then.

  Returns:
    The path of the markdown file.

  Raises:
    ValueError: for an input that is neither a workdir with runs, a
      report.json nor a reference name, or runs that cannot be compared
      (naming the command that makes them comparable).
  """
  paths = inputs_lib.resolve_inputs(inputs)
  compare_ = len(paths) > 1
  labels = inputs_lib.labels(paths, names) if compare_ else [None]
  experiments, results, curves, selection = [], [], {}, {}
  for path, label in zip(paths, labels, strict=True):
    name, entries, input_curves, input_selection = inputs_lib.load_input(
        path)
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
  if compare_ and not all_pairs:
    results, curves, selection = _like_for_like(results, curves, selection,
                                                labels[0])
  stem = 'comparison' if compare_ else 'report'
  data = {'experiment': experiment, 'results': results}
  text = markdown(experiment, results)
  if partial:
    data['partial'] = partial
    head, _, rest = text.partition('\n')
    text = (f'{head}\n\n> **Partial: {partial}.** The verdicts are those '
            'of the jobs done so far; the sweep rewrites this report as '
            f'each job ends, and in full at its end.\n{rest}')
  table = report_metrics.target_metrics(results, experiments[0], threshold)
  data['metric_verdicts'] = report_metrics.metric_verdicts(results, table)
  text += '\n'.join(report_metrics.markdown(table, data['metric_verdicts'])
                    + ([''] if table else []))
  data['metrics'] = {t: {m: {k: v for k, v in row.items() if k != 'per_run'}
                         for m, row in methods.items()}
                     for t, methods in table.items()}
  if compare_:
    data['verdicts'] = _verdicts(results, labels, phase, paths[0], all_pairs)
    text += '\n'.join(compare.verdict_markdown(data['verdicts']))
  else:
    for r in results:
      r.pop('label')
    # Each method's verdict against the workdir's own PPO, where it has one.
    data['verdicts'] = compare.ppo_verdicts(results, phase)
    if data['verdicts']:
      text += '\n'.join(compare.verdict_markdown(data['verdicts'])) + '\n'
    data['sweeps'] = inputs_lib.load_sweeps(paths[0])
    # The workdir's config, so that a report stands for its workdir
    # wherever settings are compared (`launch.leaderboard`'s mixed rows).
    config_path = os.path.join(paths[0], 'config.json')
    if os.path.isdir(paths[0]) and os.path.isfile(config_path):
      with open(config_path) as f:
        data['config'] = json.load(f)
    text += provenance_markdown(results, data['sweeps'])
    data['evaluation'] = _evaluation(paths[0])
    text += _evaluation_markdown(data['evaluation'])
    text += _watch_markdown(paths[0], out_dir)
  os.makedirs(out_dir, exist_ok=True)
  with atomic.atomic_open(os.path.join(out_dir, stem + '.json'), 'w') as f:
    json.dump(data, f, indent=1)
  prefix = 'comparison_' if compare_ else ''
  if curves and not partial:
    plots.plot_curves(curves, os.path.join(out_dir, prefix + 'curves.png'))
    text += (f'\n![success curves]({prefix}curves.png)\n'
             f'\n![reward curves]({prefix}curves_reward.png)\n')
  if selection and not partial:
    selection_plot.plot_selection(selection,
                         os.path.join(out_dir, prefix + 'selection.png'))
    text += f'\n![source selection]({prefix}selection.png)\n'
  md_path = os.path.join(out_dir, stem + '.md')
  with atomic.atomic_open(md_path, 'w') as f:
    f.write(text)
  return md_path

"""Reports of finished sweeps: the paper's tables, IQM with CIs, and plots.

    python -m launch.report WORKDIR                        # report.md
    python -m launch.report WORKDIR ref:insert4            # comparison.md
    python -m launch.report --references                   # the ref: names

Each input is a sweep's workdir, a `report.json`, or a shipped reference
report by name (`ref:insert4`, `ref:paper_protocol/insert4`; a short name
is looked up under the protocol of the first workdir given,
`launch.scoring.results`). One input gives its report; several give a comparison,
each method labelled with its input (`--names`, default the shortest unique
tail of each path), with the verdicts of the first input's methods against
the others', like for like: each against the same method and against PPO
on its network (`--all_pairs`: against every method;
`launch.scoring.compare`). Writes into `--out` (default: the
first workdir), as `report.*` for one input and `comparison.*` for several
(so a comparison never overwrites a sweep's own report):
- `report.md`: per target, PPO first, the paper's Tables III/IV format
  (averaged reward and success in five phases, 20/40/60/80/100% of
  training), the final-phase success as an interquartile mean with a 95%
  stratified bootstrap interval (`launch.scoring.stats`), and every other method's
  difference from PPO in it; then each method's transfer metrics (area,
  jumpstart, final success, time to threshold: `launch.scoring.metrics`)
  and its verdict against PPO on its network on each of them;
- `report.json`: the same, machine-readable (see `results.build_results`);
- `curves.png`, `curves_reward.png` and `selection.png` (`launch.scoring.plots`).
"""

import json
import os

from absl import app
from absl import flags

import baselines
from hetero_suite import atomic
from launch.scoring import compare
from launch.scoring import inputs as inputs_lib
from launch.scoring import metrics
from launch.scoring import shipped
from launch.scoring import report as report_lib


def reference_listing():
  """A line per shipped reference report: its `ref:` name, the protocol its
  runs were made under, and, where it differs, the file the name means as
  a short name, which is looked up under the protocol of the workdir it is
  compared with (`inputs_lib.reference_path`)."""
  names = inputs_lib.reference_names()
  width = max(len(inputs_lib.REFERENCE_PREFIX + n) for n in names)
  lines = []
  for name in names:
    with open(os.path.join(baselines.SCORES_DIR, name + '.json')) as f:
      entries = json.load(f)['results']
    used = sorted({str(e.get('protocol') or 'gae') for e in entries})
    line = (f'{inputs_lib.REFERENCE_PREFIX + name:<{width}}  '
            f'{", ".join(used)} protocol, {len(entries)} entries')
    for protocol in ('paper', 'gae'):
      path = inputs_lib.reference_path(name, protocol)
      meant = os.path.relpath(path, baselines.SCORES_DIR)[:-len('.json')]
      if meant != name:
        line += (f'; beside a {protocol}-protocol workdir it means '
                 f'{inputs_lib.REFERENCE_PREFIX + meant}')
    lines.append(line)
  return lines


def main(argv):
  inputs = argv[1:]
  if flags.FLAGS.references:
    print('\n'.join(reference_listing()))
    return
  if not inputs:
    raise SystemExit('error: give at least one workdir, report.json or '
                     'ref:NAME (python -m launch.report --references lists '
                     'the names).')
  if flags.FLAGS.phase not in (20, 40, 60, 80, 100):
    raise SystemExit(f'error: --phase must be 20, 40, 60, 80 or 100, got '
                     f'{flags.FLAGS.phase}.')
  try:
    threshold = (None if flags.FLAGS.threshold is None
                 else metrics.check_threshold(flags.FLAGS.threshold))
  except ValueError as err:
    raise SystemExit(f'error: {err}') from None
  try:
    paths = inputs_lib.resolve_inputs(shipped.inputs(inputs))
    out = flags.FLAGS.out or next((p for p in paths if os.path.isdir(p)),
                                  None)
    if out is None:
      for path in paths:  # Says which input is no report at all, if any.
        inputs_lib.load_input(path)
      raise ValueError('no input is a workdir, so give --out for the '
                       'report\'s files.')
    if flags.FLAGS.paper_table:
      results = [r for path in paths for r in inputs_lib.load_input(path)[1]]
      table = flags.FLAGS.paper_table
      text = compare.paper_table_markdown(compare.paper_table(results, table),
                                          table)
      path = os.path.join(out, f'paper_table_{table}.md')
      os.makedirs(out, exist_ok=True)
      with atomic.atomic_open(path, 'w') as f:
        f.write(text)
      print(text + f'\n{path}')
      return
    print(report_lib.write_report(paths, out, flags.FLAGS.names,
                                  flags.FLAGS.phase // 20 - 1, threshold,
                                  all_pairs=flags.FLAGS.all_pairs))
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None


if __name__ == '__main__':
  flags.DEFINE_string('out', None, 'Output directory (default: the first '
                      'input that is a workdir).')
  flags.DEFINE_list('names', None, 'A label per input, in order (default: '
                    'the shortest unique tail of each input\'s path).')
  flags.DEFINE_bool('all_pairs', False, 'Compare each method of the first '
                    'input with every method of the others (default: like '
                    'for like, the same method and PPO on its network).')
  flags.DEFINE_integer('phase', 100, 'The phase the verdicts compare: 20, 40, '
                       '60, 80 or 100 (% of training; default the final one).')
  flags.DEFINE_enum('paper_table', None, ['III', 'IV'], "Print the paper's "
                    'Table III (the inputs: reacher3 and reacher4) or IV '
                    '(insert3 and insert4) from the inputs, beside the '
                    "paper's values, into paper_table_<T>.md.")
  flags.DEFINE_bool('references', False, 'List the shipped reference reports '
                    '(ref:NAME) and exit.')
  flags.DEFINE_string('threshold', None, 'The time-to-threshold success '
                      'level, in (0, 1) (default: each target\'s tier\'s, '
                      'configs/tiers.py).')
  app.run(main)

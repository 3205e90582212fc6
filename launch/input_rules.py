"""The source-input rules side by side on the paper's eight targets.

    python -m launch.input_rules STUDY_DIR [--out=DIR] [--method=apgt_a0.5]

A source sees the target's values of the state dims it never saw vary
through one of `agents.sources.CONSTANT_INPUTS` ('clip', 'mean', 'centre').
STUDY_DIR holds one workdir (or its report.json) per rule and experiment,
`STUDY_DIR/<rule>/<experiment>` (or `<experiment>.json`), as the input_rules_lib.study's
commands write them (docs/results.md; the committed input_rules_lib.study is
`baselines/input_rules/`):

    python -m launch.run --config=configs/reacher3.py \
        --config.methods=apgt_a0.25,apgt_a0.5 \
        --config.apgt.source_constants=clip \
        --workdir=STUDY_DIR/clip/reacher3

The rule is decided by source selection, not by the gain (the criterion
written in configs/base.py before the input_rules_lib.study ran, `choose`): the rule under
which `--method` selects the paper's right sources (G1 for g, G1 or G4 for
g': Figs. 9, 13, 17 and 21) with a share above 0.5 in the phase holding
episode 500 on the most targets wins; a tie goes to the higher mean share,
and a tie in that to the rule first in `CONSTANT_INPUTS` ('clip', the
literal one). The gains are reported beside it: each method's success minus
PPO's, per target and per table (III, IV), at the 40% phase and at the
end, with paired stratified-bootstrap 95% intervals. PPO does not read
sources, so its runs are the shipped reference scores of the workdirs'
protocol (`ref:<experiment>`), which must share their episodes, time
limit, protocol, seeds and PPO config (`_ppo_reference`); a input_rules_lib.study that
differs in any of them is refused, naming what differs. Writes
`input_rules.md` and `.json` to `--out`.

Where each side's PPO config comes from: a input_rules_lib.study workdir records the whole
config in its `config.json`; a report.json (a input_rules_lib.study's, and every shipped
reference) records none of it, only the `python -m launch.run` command of
each entry (`commands`; the report's `sweeps` hold the same lines). For a
report the config is rebuilt from that command (`command_ppo_config`): the
named config file's `get_config` under the entry's protocol (the shipped
`configs/<experiment>.py` set no PPO key of their own), with the command's
`--config.ppo.*` overrides. That rebuild reads this code's defaults, so a
default changed between the reference's commit and the input_rules_lib.study's is not
seen (each entry's `commits` name them), and an entry without a recorded
command (made before they were) is not checked for its config.
"""

import json
import os

from absl import app
from absl import flags
import numpy as np

import baselines
from hetero_suite import atomic
from launch.scoring import shipped
from launch.scoring import input_rules as input_rules_lib


def _table_targets():
  """{table: its four targets}, as baselines/paper_tables.json lists them."""
  return {name: spec['targets']
          for name, spec in baselines.paper_tables().items()}


def _gain(g):
  d, lo, hi = g
  return f'{d:+.2f} [{lo:+.2f}, {hi:+.2f}]'


def markdown(data):
  """Per method: a row per target and table, a column per rule."""
  rules = list(data['rules'])
  lines = [f'Chosen rule: **{data["chosen"]}** (on {data["method"]}: '
           + '; '.join(f'{r} {s["targets_above_half"]} targets above 0.5, '
                       f'mean share {s["mean_share"]:.2f}'
                       for r, s in data['score'].items()) + ').', '']
  methods = sorted({m for r in rules for m in data['rules'][r]
                    if m in input_rules_lib.METHODS})
  for m in methods:
    lines += [f'### {m}', '',
              '| target | ' + ' | '.join(rules) + ' |',
              '|---|' + '---|' * len(rules)]
    targets = sorted(data['rules'][rules[0]][m]['targets'])
    for t in targets:
      cells = []
      for r in rules:
        c = data['rules'][r][m]['targets'][t]
        cells.append(f'{c["share"]:.2f} · {_gain(c["gains"]["40%"])} · '
                     f'{_gain(c["gains"]["end"])}')
      lines.append(f'| {t} | ' + ' | '.join(cells) + ' |')
    for table, targets_of in _table_targets().items():
      if table not in data['rules'][rules[0]][m]['tables']:
        continue
      cells = []
      for r in rules:
        # The table's share: the mean of its four targets' shares.
        share = np.mean([data['rules'][r][m]['targets'][t]['share']
                         for t in targets_of])
        gain = data['rules'][r][m]['tables'][table]
        cells.append(f'{share:.2f} · {_gain(gain["40%"])} · '
                     f'{_gain(gain["end"])}')
      lines.append(f'| Table {table} | ' + ' | '.join(cells) + ' |')
    lines.append('')
  lines.append('Each cell: the share of the right sources (G1 for g, G1 and '
               'G4 for g\'; a table\'s: the mean over its four targets) in '
               'the phase holding episode 500 · success minus '
               'PPO\'s at 40% · at the end, with paired stratified-bootstrap '
               '95% intervals; 20 runs each; PPO from the shipped reference '
               'scores.')
  return '\n'.join(lines) + '\n'


def main(argv):
  if len(argv) != 2:
    raise SystemExit('error: give one input_rules_lib.study directory (STUDY_DIR/<rule>/'
                     '<experiment>).')
  # `baselines/input_rules`, as the docs write it, from any folder.
  study_dir = shipped.resolve(argv[1])
  if not os.path.exists(study_dir):
    raise SystemExit(f'error: {shipped.missing(argv[1], "input_rules_lib.study directory")}')
  try:
    data = input_rules_lib.study(study_dir, flags.FLAGS.method)
  except (ValueError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  out = flags.FLAGS.out
  os.makedirs(out, exist_ok=True)
  text = markdown(data)
  with atomic.atomic_open(os.path.join(out, 'input_rules.md'), 'w') as f:
    f.write(text)
  with atomic.atomic_open(os.path.join(out, 'input_rules.json'), 'w') as f:
    json.dump(data, f, indent=1)
  print(text)


if __name__ == '__main__':
  flags.DEFINE_string('out', '.', 'Where input_rules.md and .json go.')
  flags.DEFINE_enum('method', 'apgt_a0.5', list(input_rules_lib.METHODS),
                    'The method whose selection decides the rule.')
  app.run(main)

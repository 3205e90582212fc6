"""Every method ranked per tier, with intervals: the suite's leaderboard.

    python -m launch.leaderboard REPORTS_OR_WORKDIRS... [--names=...] [--out=DIR]
    python -m launch.leaderboard [WORKDIR...] --references [--out=DIR]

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


import json
import os

from absl import app
from absl import flags

from hetero_suite import atomic
from launch.scoring import board
from launch.scoring import board_plots
from launch.scoring import board_render
from launch.scoring import board_rows


def main(argv):
  inputs = list(argv[1:])
  if flags.FLAGS.references:
    inputs += board_rows.reference_inputs()
  if not inputs:
    raise SystemExit('error: give reports or workdirs, or --references '
                     '(e.g. python -m launch.leaderboard WORKDIR '
                     '--references).')
  try:
    boards = board.build(inputs, names=flags.FLAGS.names,
                   budget_check=flags.FLAGS.budget_check)
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  out = flags.FLAGS.out
  os.makedirs(out, exist_ok=True)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.json'), 'w') as f:
    json.dump({'boards': boards}, f, indent=1)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.md'), 'w') as f:
    f.write(board_render.markdown(boards))
  board_plots.plot(boards, os.path.join(out, 'leaderboard.png'))
  costs = board_plots.plot_cost(boards, os.path.join(out, 'leaderboard_cost.png'))
  print(board_render.summary(boards))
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

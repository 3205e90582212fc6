"""Every method ranked per tier, with intervals: the suite's leaderboard.

    python -m launch.leaderboard REPORTS_OR_WORKDIRS... [--names=...] [--out=DIR]
    python -m launch.leaderboard [WORKDIR...] --references [--out=DIR]
        [--rank_by=area|final|jumpstart|time_to_threshold] [--threshold=T]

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
- Metrics (`launch.scoring.metrics`), each run's from its five phases:
  area (the mean of the five: the area under its success curve), jumpstart
  (the first), final success (the last), time to threshold (the fraction
  of the budget at which its curve first reaches the tier's threshold,
  `configs/tiers.py`, or `--threshold`); and each row's transfer ratio and
  forward transfer against PPO on its network.
- Rank: by `--rank_by` (default area; `--rank_by=final` is the board as it
  ranked before the area), rliable's aggregate IQM (the interquartile mean
  over all runs of all the tier's targets pooled), with a 95% stratified
  bootstrap interval (`stats.REPS` resamples); time to threshold ranks
  lower-is-better.
- Groups: walking down the ranking, a method opens a new group when the
  95% interval of its aggregate-IQM difference (of the ranking metric)
  from the current group's leader excludes 0. The interval is the paired stratified bootstrap where
  the two rows' runs share seeds on every target (checked from the
  entries' `job_seeds`), else the unpaired one, and the board says which.
- Also: rliable's probability of improvement of every method over every
  other, with intervals, and performance profiles (the fraction of runs
  above each level) with their bootstrap bands, of the ranking metric;
  each row's difference from PPO on its network in every metric; and the
  learning curves of the top rows beside PPO's.

Writes `leaderboard.md`, `.json`, `.png` and `leaderboard_curves.png` (and
`leaderboard_cost.png` where rows have a cost) into `--out` (default `.`),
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
from launch.scoring import metrics


def main(argv):
  # Bad values are refused before any input is read or any file written.
  try:
    rank_by = metrics.check_rank_by(flags.FLAGS.rank_by)
    threshold = (None if flags.FLAGS.threshold is None
                 else metrics.check_threshold(flags.FLAGS.threshold))
  except ValueError as err:
    raise SystemExit(f'error: {err}') from None
  inputs = list(argv[1:])
  if flags.FLAGS.references:
    inputs += board_rows.reference_inputs()
  if not inputs:
    raise SystemExit('error: give reports or workdirs, or --references '
                     '(e.g. python -m launch.leaderboard WORKDIR '
                     '--references).')
  try:
    boards = board.build(inputs, names=flags.FLAGS.names,
                         budget_check=flags.FLAGS.budget_check,
                         rank_by=rank_by, threshold=threshold)
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  out = flags.FLAGS.out
  os.makedirs(out, exist_ok=True)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.json'), 'w') as f:
    # Strict JSON: an unbounded interval end is null, never Infinity.
    json.dump({'boards': boards}, f, indent=1, allow_nan=False)
  with atomic.atomic_open(os.path.join(out, 'leaderboard.md'), 'w') as f:
    f.write(board_render.markdown(boards))
  figures = board_plots.write_figures(boards, out)
  print(board_render.summary(boards))
  files = ', '.join(['leaderboard.md', 'leaderboard.json'] + figures[:-1])
  files += f' and {figures[-1]}'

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
  # A string, so that a bad value reaches main's one-line refusal rather
  # than absl's usage dump.
  flags.DEFINE_string('rank_by', metrics.DEFAULT_RANK_BY, 'The metric that '
                      'ranks and groups each tier: '
                      + ', '.join(metrics.RANK_BY) + '.')
  flags.DEFINE_string('threshold', None, 'The time-to-threshold success '
                      'level, in (0, 1), for every tier (default: each '
                      'tier\'s own, configs/tiers.py).')
  app.run(main)

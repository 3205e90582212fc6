"""A verdict on every claim of the paper's Sec. IV, from its experiments.

    python -m launch.claims WORKDIR_OR_REPORT.json ... [--out=DIR]
        [--bootstrap=paired]
    python -m launch.claims --references      # every shipped protocol's

The inputs are the reports (or workdirs, or `ref:NAME`s) of reacher3 and
reacher4 (Table III), of insert3 and insert4 (Table IV), or of all four:
each table whose four targets the inputs hold with PPO is judged, and the
report names a table left out. Each claim compares a method with PPO on
one of the paper's tables (III: the four reacher tasks; IV: the four
insert tasks) in one phase (the transfer claim also on SMP, where the
inputs hold its rows: `apgt_a0.25@smp` against `ppo_smp`, with the
paper's MLP difference as the claimed one), the paper's way: success averaged over the
table's four tasks, each task's value the mean over its runs. The 95%
interval of the difference is a stratified bootstrap
(`stats.stratified_mean_diff`): paired by default (every resample draws
the same run indices for both methods within each task, since run k of
every method shares seed k; the runs' recorded seeds are checked, and runs
whose seeds differ are refused), or unpaired (`--bootstrap=unpaired`: each
method's runs independently). A claim is reproduced where the interval
lies on the claimed side of 0, and not reproduced where it lies on the
other side ("the opposite") or holds 0 but not the paper's difference ("no
difference"); an interval that holds both 0 and the paper's difference is
"inconclusive", neither. A cell where the paper's own table shows no
difference in the claimed direction is not counted as a claim. A group of
claims (e.g. "alpha 0.25, 0.5, 0.75 beat PPO") is partly reproduced where
only some of its members are, and inconclusive where none is and all are
inconclusive. Source selection is judged on the shares of the phase that
holds episode 500 (the paper: the right source "within about 500
episodes"), as point estimates over all runs' updates. Then every cell of
the judged tables is judged by effect size, the paper's difference beside
ours (`launch.scoring.effects`).
"""

import json
import os

from absl import app
from absl import flags

from hetero_suite import atomic
from launch.scoring import shipped
from launch.scoring import claims as claims_lib


def _write(out, stem, text, data):
  os.makedirs(out, exist_ok=True)
  with atomic.atomic_open(os.path.join(out, stem + '.md'), 'w') as f:
    f.write(text)
  with atomic.atomic_open(os.path.join(out, stem + '.json'), 'w') as f:
    json.dump(data, f, indent=1)


def main(argv):
  inputs = argv[1:]
  paired = flags.FLAGS.bootstrap == 'paired'
  try:
    if flags.FLAGS.references:
      for protocol, paths in claims_lib.shipped_inputs().items():
        text, data = claims_lib.claims_of(paths, paired)
        _write(flags.FLAGS.out, f'claims_{protocol}', text, data)
        print(f'# {protocol} protocol\n\n{text}')
      return
    if not inputs:
      raise SystemExit('error: give the reports or workdirs of reacher3 and '
                       'reacher4 (Table III), of insert3 and insert4 (Table '
                       'IV), or of all four; or --references.')
    text, data = claims_lib.claims_of(shipped.inputs(inputs), paired)
  except (ValueError, KeyError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  _write(flags.FLAGS.out, 'claims', text, data)
  print(text)


if __name__ == '__main__':
  flags.DEFINE_string('out', '.', 'Where claims.md and claims.json go.')
  flags.DEFINE_enum('bootstrap', 'paired', ['paired', 'unpaired'],
                    'Resample runs k of both methods together (they share '
                    'seed k) or each method\'s runs independently.')
  flags.DEFINE_bool('references', False, 'Judge every protocol whose '
                    'reference scores are shipped, into claims_<protocol>.md.')
  app.run(main)

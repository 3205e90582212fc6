"""Rerun one cell of a reference report and check that it reproduces.

    python -m launch.reproduce REPORT --target=reacher3/g --method=apgt_a0.5 \
        [--workdir=DIR] [--judge=auto|bits|stats]

REPORT is a report.json or a `ref:NAME` (`python -m launch.report
--references` lists them). The cell (a target and a method, all its runs)
is trained again in `--workdir` (default: a fresh temporary one) by the
command its entry recorded, restricted to that target and method, its runs
batched into jobs as the reference's were (`job_seeds`: batched and single
runs agree only up to float32 rounding, which a run then amplifies).

Which guarantee holds depends on the machine (`launch.sweep.machine`): float32
kernels round differently per CPU instruction set (AVX2, AVX-512), so
bits are promised only on the same CPU capability and the same torch,
numpy, MuJoCo and dm_control. Where the entries' `machines` agree, the new
entry is compared with the reference's key by key: every number of every
run (per-phase returns and success, final success, selection shares, env
steps) and the sources' SHA-256; only the wall time, the commits, the
commands and the CPU model may differ. Where they differ, or the
reference records none (reports made before they were recorded), one line
says what differs and the rerun is judged statistically instead: a rerun
that matches bit for bit all the same passes; else the cell's setup
(`SETUP_KEYS`) must match exactly, and in each of the five phases the
per-run success, paired by seed, must be consistent with the reference's:
the 99% bootstrap interval of the mean paired difference (rerun minus
reference) must hold 0 (99% per phase: Bonferroni's bound keeps the chance
that an honest rerun fails any of the five phases under 5%). `--judge=bits` or `--judge=stats` forces either.
Exits 0 when the cell reproduces, 1 (naming the keys or the phases that
differ) when it does not.
"""

import json
import os
import shlex
import subprocess
import sys
import tempfile

from absl import app
from absl import flags

from launch.sweep import reproduce as reproduce_lib
from launch.scoring import inputs as inputs_lib


def main(argv):
  if len(argv) != 2:
    raise SystemExit('error: give one report (a report.json or ref:NAME).')
  target, method = flags.FLAGS.target, flags.FLAGS.method
  try:
    reproduce_lib.check_judge(flags.FLAGS.judge)
    path = inputs_lib.resolve_inputs([argv[1]])[0]
    with open(path) as f:
      reference = reproduce_lib.entry_of(json.load(f), target, method)
    workdir = flags.FLAGS.workdir or tempfile.mkdtemp(prefix='reproduce_')
    env, command = reproduce_lib.rerun_command(reference, target, method, workdir)
  except (ValueError, OSError, KeyError) as err:
    raise SystemExit(f'error: {err}') from None
  print(' '.join(shlex.quote(c) for c in command))
  done = subprocess.run(command, env=dict(os.environ, **env), check=False)
  if done.returncode:
    raise SystemExit(f'error: the rerun exited {done.returncode}.')
  with open(os.path.join(workdir, 'report.json')) as f:
    new = reproduce_lib.entry_of(json.load(f), target, method)
  cell, where = f'{target}:{method}', f'{path} against {workdir}'
  judge, why = reproduce_lib.judgement(reference, new, flags.FLAGS.judge)
  if why:
    print(why)
  diff = reproduce_lib.differences(reference, new)
  if not diff:
    # Bits that agree answer either reproduce_lib.judgement.
    print(f'{cell} reproduces bit for bit ({reference["num_seeds"]} runs; '
          f'{where}).')
    return
  if judge == 'bits':
    print(f'{cell} does NOT reproduce: {", ".join(diff)} differ ({where}).')
    sys.exit(1)
  print(f'Not bit for bit ({", ".join(diff)} differ); per-run success per '
        f'phase, rerun minus reference, paired by seed, mean '
        f'[{reproduce_lib.CONFIDENCE:.0%} interval, per phase]:')
  try:
    ok, lines = reproduce_lib.statistical_verdict(reference, new)
  except ValueError as err:
    raise SystemExit(f'error: {err}') from None
  print('\n'.join(lines))
  if not ok:
    print(f'{cell} does NOT reproduce statistically ({where}).')
    sys.exit(1)
  print(f'{cell} reproduces statistically: every phase\'s interval holds 0 '
        f'({reference["num_seeds"]} runs; {where}).')


if __name__ == '__main__':
  flags.DEFINE_string('target', None, 'The cell\'s target, e.g. reacher3/g.')
  flags.DEFINE_string('method', None, 'The cell\'s method, e.g. apgt_a0.5.')
  flags.DEFINE_string('workdir', '', 'Where to rerun it; empty: a fresh '
                      'temporary directory.')
  flags.DEFINE_string('judge', 'auto', 'bits: compare every number; stats: '
                      'per-phase paired intervals; auto: bits where the '
                      'machines agree (launch.sweep.machine), else stats.')
  flags.mark_flags_as_required(['target', 'method'])
  app.run(main)

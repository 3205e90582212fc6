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

from launch.sweep import machine as machine_lib
from launch.scoring import inputs as inputs_lib
from launch.scoring import results as results_lib
from launch.scoring import stats

# What a rerun may change: when, by what and where it ran, not what it
# measured (where it ran decides how it is judged, `judgement`).
PROVENANCE_KEYS = ('wall_seconds', 'commits', 'commands', 'machines')
# What defines the cell, so must match even when the numbers are judged
# statistically (the batching aside: it changes only the rounding).
SETUP_KEYS = ('num_seeds', 'episodes', 'time_limit', 'protocol',
              'budget_unit', 'source_sha256')
JUDGES = ('auto', 'bits', 'stats')
# Per phase; five phases at 99% fail an honest rerun at most 5% of the time
# (Bonferroni), where five at 95% would fail up to 23%.
CONFIDENCE = 0.99
_OWN_FLAGS = ('--workdir', '--config.targets', '--config.methods',
              '--config.num_seeds', '--config.seed_offset',
              '--config.seeds_per_job')


def entry_of(report, target, method):
  """The entry of (target, method) in a report's data.

  Raises:
    ValueError: naming the cells the report holds.
  """
  for r in report['results']:
    if (r['target'], r['method']) == (target, method):
      return r
  cells = ', '.join(f'{r["target"]}:{r["method"]}' for r in report['results'])
  raise ValueError(f'No cell {target}:{method} in the report; it holds '
                   f'{cells}.')


def rerun_command(entry, target, method, workdir):
  """(environment, argv) of the entry's last recorded command, restricted
  to the cell and writing to `workdir`.

  Raises:
    ValueError: for an entry without a `launch.run` command.
  """
  commands = entry.get('commands') or []
  if not commands or 'launch.run' not in commands[-1]:
    raise ValueError(f'{target}:{method} records no launch.run command '
                     f'({commands!r}).')
  env, argv = {}, []
  tokens = shlex.split(commands[-1])
  while tokens and '=' in tokens[0] and not tokens[0].startswith('-'):
    key, value = tokens.pop(0).split('=', 1)
    env[key] = value
  for token in tokens[tokens.index('launch.run') + 1:]:
    if token.split('=', 1)[0] not in _OWN_FLAGS:
      argv.append(token)
  # The runs batched as the reference's jobs batched them (a report
  # without `job_seeds`: one job of all its runs).
  blocks = entry.get('job_seeds') or [list(range(entry['num_seeds']))]
  sizes = [len(b) for b in blocks]
  if any(s != sizes[0] for s in sizes[:-1]) or sizes[-1] > sizes[0] or (
      sum(blocks, []) != list(range(blocks[0][0], blocks[0][0]
                                    + sum(sizes)))):
    raise ValueError(f'{target}:{method} was trained in jobs of seeds '
                     f'{blocks}, which no seeds_per_job repeats.')
  argv += [f'--config.targets={target}', f'--config.methods={method}',
           f'--config.num_seeds={sum(sizes)}',
           f'--config.seed_offset={blocks[0][0]}',
           f'--config.seeds_per_job={sizes[0]}', f'--workdir={workdir}']
  return env, [sys.executable, '-m', 'launch.run'] + argv


def differences(reference, new):
  """The keys (outside `PROVENANCE_KEYS`) whose values differ, as written
  (a NaN, e.g. a phase without episodes, equals a NaN)."""
  keys = (set(reference) | set(new)) - set(PROVENANCE_KEYS)
  return sorted(k for k in keys if json.dumps(reference.get(k), sort_keys=True)
                != json.dumps(new.get(k), sort_keys=True))


def check_judge(judge):
  """Raises ValueError for a `--judge` other than `JUDGES`."""
  if judge not in JUDGES:
    raise ValueError(f'--judge={judge}; valid: {", ".join(JUDGES)}.')


def judgement(reference, new, judge='auto'):
  """('bits' or 'stats', the line that says why, or None).

  `auto`: bits where both entries' machines are known and agree on what
  a run's bits depend on (`launch.sweep.machine.differences`), else statistics.
  """
  check_judge(judge)
  diff = '; '.join(machine_lib.differences(reference.get('machines'),
                                           new.get('machines')))
  if judge == 'bits' or (judge == 'auto' and not diff):
    return 'bits', (f'machine: {diff}; judging bit for bit all the same '
                    '(--judge=bits).') if diff else None
  if diff:
    return 'stats', (f'machine: {diff}; bits are promised only on the same '
                     'CPU capability and versions, so the rerun is judged '
                     'statistically.')
  return 'stats', 'judging statistically (--judge=stats).'


def phase_differences(reference, new, reps=2000, seed=0):
  """[(phase, mean, lo, hi)] of the per-run success of every phase (0-4),
  rerun minus reference, paired by seed, with a `CONFIDENCE` bootstrap
  interval.

  Raises:
    ValueError: for an entry without per-run phase success, or runs whose
      seeds differ.
  """
  seeds = ([results_lib.entry_seeds(new)],
           [results_lib.entry_seeds(reference)])
  out = []
  for phase in range(results_lib.NUM_PHASES):
    a = results_lib.phase_scores(new, phase)
    b = results_lib.phase_scores(reference, phase)
    if a is None or b is None:
      raise ValueError('An entry has no per-run success per phase '
                       '(phases.success_per_run), so it cannot be judged '
                       'statistically.')
    out.append((phase, *stats.stratified_mean_diff(
        [a], [b], reps=reps, confidence=CONFIDENCE, seed=seed, paired=True,
        seeds=seeds)))
  return out


def phase_name(phase):
  """'phase 3 (to 60%)': phases counted from 1, as the report's table."""
  share = 100 * (phase + 1) // results_lib.NUM_PHASES
  return f'phase {phase + 1} (to {share}%)'


def statistical_verdict(reference, new):
  """(reproduces, lines): the setup keys that differ, too few runs, or
  each phase's paired difference, and whether every phase's interval
  holds 0.

  Raises:
    ValueError: as `phase_differences`.
  """
  setup = [k for k in SETUP_KEYS if json.dumps(
      reference.get(k), sort_keys=True) != json.dumps(new.get(k),
                                                      sort_keys=True)]
  if setup:
    return False, [f'the cell\'s setup differs: {", ".join(setup)}.']
  if reference['num_seeds'] < stats.MIN_RUNS:
    # A percentile bootstrap over so few runs collapses to (nearly) a
    # point, which would fail any rerun that is not bit for bit.
    return False, [f'too few runs to judge statistically ('
                   f'{reference["num_seeds"]}; need {stats.MIN_RUNS}).']
  rows = phase_differences(reference, new)
  lines = [f'  {phase_name(p)}: {mean:+.3f} [{lo:+.3f}, {hi:+.3f}]'
           for p, mean, lo, hi in rows]
  off = [phase_name(p) for p, _, lo, hi in rows if not lo <= 0 <= hi]
  if off:
    lines.append(f'the {CONFIDENCE:.0%} interval excludes 0 in '
                 f'{", ".join(off)}.')
  return not off, lines


def main(argv):
  if len(argv) != 2:
    raise SystemExit('error: give one report (a report.json or ref:NAME).')
  target, method = flags.FLAGS.target, flags.FLAGS.method
  try:
    check_judge(flags.FLAGS.judge)
    path = inputs_lib.resolve_inputs([argv[1]])[0]
    with open(path) as f:
      reference = entry_of(json.load(f), target, method)
    workdir = flags.FLAGS.workdir or tempfile.mkdtemp(prefix='reproduce_')
    env, command = rerun_command(reference, target, method, workdir)
  except (ValueError, OSError, KeyError) as err:
    raise SystemExit(f'error: {err}') from None
  print(' '.join(shlex.quote(c) for c in command))
  done = subprocess.run(command, env=dict(os.environ, **env), check=False)
  if done.returncode:
    raise SystemExit(f'error: the rerun exited {done.returncode}.')
  with open(os.path.join(workdir, 'report.json')) as f:
    new = entry_of(json.load(f), target, method)
  cell, where = f'{target}:{method}', f'{path} against {workdir}'
  judge, why = judgement(reference, new, flags.FLAGS.judge)
  if why:
    print(why)
  diff = differences(reference, new)
  if not diff:
    # Bits that agree answer either judgement.
    print(f'{cell} reproduces bit for bit ({reference["num_seeds"]} runs; '
          f'{where}).')
    return
  if judge == 'bits':
    print(f'{cell} does NOT reproduce: {", ".join(diff)} differ ({where}).')
    sys.exit(1)
  print(f'Not bit for bit ({", ".join(diff)} differ); per-run success per '
        f'phase, rerun minus reference, paired by seed, mean '
        f'[{CONFIDENCE:.0%} interval, per phase]:')
  try:
    ok, lines = statistical_verdict(reference, new)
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

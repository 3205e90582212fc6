"""One cell of a report rerun and judged (`launch.reproduce` is the
command): the rerun's command from the entry's, the differences of two
entries key by key, and the verdict, bit for bit where the machines agree
and statistical where they do not (`launch.sweep.machine`)."""

import json
import shlex
import sys


from launch.scoring import results as results_lib
from launch.scoring import stats
from launch.sweep import machine as machine_lib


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

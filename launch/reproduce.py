"""Rerun one cell of a reference report and check it bit for bit.

    python -m launch.reproduce REPORT --target=reacher3/g --method=apgt_a0.5 \
        [--workdir=DIR]

REPORT is a report.json or a `ref:NAME` (`python -m launch.report
--references` lists them). The cell (a target and a method, all its runs)
is trained again in `--workdir` (default: a fresh temporary one) by the
command its entry recorded, restricted to that target and method, its runs
batched into jobs as the reference's were (`job_seeds`: batched and single
runs agree only up to float32 rounding, which a run then amplifies), and its
new entry is compared with the reference's, key by key: every number of
every run (per-phase returns and success, final success, selection shares,
env steps) and the sources' SHA-256. Only the wall time, the commits and
the commands may differ. Exits 0 when the cell reproduces, 1 (naming the
keys that differ) when it does not.
"""

import json
import os
import shlex
import subprocess
import sys
import tempfile

from absl import app
from absl import flags

from launch import results as results_lib

# What a rerun may change: when and by what it ran, not what it measured.
PROVENANCE_KEYS = ('wall_seconds', 'commits', 'commands')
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


def main(argv):
  if len(argv) != 2:
    raise SystemExit('error: give one report (a report.json or ref:NAME).')
  target, method = flags.FLAGS.target, flags.FLAGS.method
  try:
    path = results_lib.resolve_inputs([argv[1]])[0]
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
  diff = differences(reference, new)
  if diff:
    print(f'{target}:{method} does NOT reproduce: {", ".join(diff)} differ '
          f'({path} against {workdir}).')
    sys.exit(1)
  print(f'{target}:{method} reproduces bit for bit ({reference["num_seeds"]} '
        f'runs; {path} against {workdir}).')


if __name__ == '__main__':
  flags.DEFINE_string('target', None, 'The cell\'s target, e.g. reacher3/g.')
  flags.DEFINE_string('method', None, 'The cell\'s method, e.g. apgt_a0.5.')
  flags.DEFINE_string('workdir', '', 'Where to rerun it; empty: a fresh '
                      'temporary directory.')
  flags.mark_flags_as_required(['target', 'method'])
  app.run(main)

"""How long the commands a user meets take, each beside its goal and the
reference it is judged against, measured in the same run (issue: commands
that answer in seconds).

    python -m benchmarks.speed [--repeats=3] [--suite]

Prints, as the median of `repeats` fresh processes from a scratch folder:
- the time to import numpy, scipy.stats and matplotlib.pyplot, and the
  board (`python -m launch.leaderboard --references`): goal at most 5 s
  and at most 2x those imports;
- `python -m launch.report WORKDIR` on the sweep below: goal at most 3 s;
- the time to import torch, and a 2-run, 20-episode, one-target sweep
  (`configs/quickstart.py`, PPO on reacher3/g): goal at most 6 s and at most
  3x the torch import;
- with `--suite`, the whole test suite (`python -m pytest -q`): goal at
  most 10 minutes (it takes long: run it on an idle machine).
No test asserts on these times (tests/test_benchmarks.py runs the script at
one repeat and checks what it prints).
"""

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from absl import app
from absl import flags

FLAGS = flags.FLAGS
flags.DEFINE_integer('repeats', 3, 'Fresh processes per figure (median).')
flags.DEFINE_bool('suite', False, 'Also time the whole test suite.')

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _seconds(command, cwd, repeats):
  """Median wall seconds of `command` (a list) run `repeats` times."""
  env = dict(os.environ, MUJOCO_GL=os.environ.get('MUJOCO_GL', 'egl'),
             PYTHONPATH=ROOT + os.pathsep + os.environ.get('PYTHONPATH', ''))
  times = []
  for _ in range(repeats):
    start = time.perf_counter()
    subprocess.run(command, cwd=cwd, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    times.append(time.perf_counter() - start)
  return statistics.median(times)


def _line(name, seconds, goal, reference=None, factor=None):
  text = f'{name}: {seconds:.2f} s (goal <= {goal:g} s'
  if reference is not None:
    text += (f'; {seconds / reference:.2f} x the reference, goal <= '
             f'{factor:g} x')
  met = seconds <= goal and (reference is None or
                             seconds <= factor * reference)
  return text + ('): met' if met else '): NOT met')


def main(argv):
  del argv
  python = sys.executable
  repeats = FLAGS.repeats
  scratch = tempfile.mkdtemp(prefix='speed-')
  try:
    plain = _seconds([python, '-c', 'import numpy, scipy.stats, '
                      'matplotlib.pyplot'], scratch, repeats)
    torch_import = _seconds([python, '-c', 'import torch'], scratch, repeats)
    print(f'reference: import numpy, scipy.stats, matplotlib.pyplot: '
          f'{plain:.2f} s')
    print(f'reference: import torch: {torch_import:.2f} s')
    board = _seconds([python, '-m', 'launch.leaderboard', '--references',
                      f'--out={scratch}/board'], scratch, repeats)
    print(_line('launch.leaderboard --references', board, 5, plain, 2))
    workdir = os.path.join(scratch, 'sweep')
    sweep = []
    for k in range(repeats):
      shutil.rmtree(workdir, ignore_errors=True)
      sweep.append(_seconds(
          [python, '-m', 'launch.run', '--config=configs/quickstart.py',
           '--config.methods=ppo', '--config.num_seeds=2',
           '--config.episodes=20', f'--workdir={workdir}'], scratch, 1))
      del k
    print(_line('a 2-run, 20-episode, one-target sweep',
                statistics.median(sweep), 6, torch_import, 3))
    report = _seconds([python, '-m', 'launch.report', workdir], scratch,
                      repeats)
    print(_line('launch.report WORKDIR', report, 3))
    if FLAGS.suite:
      suite = _seconds([python, '-m', 'pytest', '-q', '-p',
                        'no:cacheprovider'], ROOT, 1)
      print(_line('the whole test suite', suite, 600))
    else:
      print('the whole test suite: not timed (pass --suite; goal <= 600 s)')
  finally:
    shutil.rmtree(scratch, ignore_errors=True)


if __name__ == '__main__':
  app.run(main)

"""A stop loses at most the work since the last checkpoint: the check a user
can repeat (docs/launcher.md).

    python -m benchmarks.resume_check [--runs=4] [--episodes=3000]
        [--checkpoint_seconds=2] [--kill_at=0.7] [--workdir=/tmp/resume_check]

Runs PPO on reacher3/g three ways through `python -m launch.run`:
uninterrupted (its wall time T, and its number of updates U); with mid-job
checkpoints, SIGKILLed (the whole process group) once `kill_at` x U updates
are done (about `kill_at` of its time: a fixed delay would miss the mark
when the machine's load changes between the runs); and the same command
rerun. Prints
T, the rerun's wall time and its ratio to T (the goal: under 0.5 at a kill
at 70%), and whether the rerun's records equal the uninterrupted ones,
number for number. Times include each launch's start-up (a few seconds:
torch, MuJoCo, the pre-start check).
"""

import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

from absl import app
from absl import flags

FLAGS = flags.FLAGS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NUMBERS = ('returns', 'success', 'lengths', 'env_steps', 'updates')


def _command(workdir, *extra):
  return [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
          '--config.targets=reacher3/g', '--config.methods=ppo',
          f'--config.num_seeds={FLAGS.runs}',
          f'--config.episodes={FLAGS.episodes}', f'--workdir={workdir}',
          *extra]


def numbers(workdir):
  """{record file: the numbers a resume must keep} of a workdir's runs."""
  out = {}
  for path in sorted(glob.glob(os.path.join(workdir, 'runs', '*.json'))):
    with open(path) as f:
      record = json.load(f)
    out[os.path.basename(path)] = {k: record[k] for k in NUMBERS}
  return out


def _updates(workdir):
  """Updates the job has logged so far (a line each in its metrics)."""
  total = 0
  for path in glob.glob(os.path.join(workdir, 'metrics', '*.jsonl')):
    with open(path) as f:
      total += sum(1 for _ in f)
  return total


def _timed(command, env):
  start = time.time()
  subprocess.run(command, cwd=ROOT, env=env, check=True,
                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
  return time.time() - start


def main(argv):
  del argv
  env = dict(os.environ, MUJOCO_GL=os.environ.get('MUJOCO_GL', 'egl'))
  shutil.rmtree(FLAGS.workdir, ignore_errors=True)
  whole = os.path.join(FLAGS.workdir, 'whole')
  killed = os.path.join(FLAGS.workdir, 'killed')
  every = f'--config.checkpoint_seconds={FLAGS.checkpoint_seconds}'
  print(f'PPO on reacher3/g, {FLAGS.runs} runs x {FLAGS.episodes} episodes',
        flush=True)
  full = _timed(_command(whole, '--config.checkpoint_seconds=0'), env)
  print(f'uninterrupted: {full:.1f} s', flush=True)
  updates = _updates(whole)
  driver = subprocess.Popen(_command(killed, every), cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
  start = time.time()
  while _updates(killed) < FLAGS.kill_at * updates:
    if driver.poll() is not None:
      raise SystemExit('the run ended before the kill')
    time.sleep(0.05)
  os.killpg(driver.pid, signal.SIGKILL)
  driver.wait()
  print(f'SIGKILLed at update {_updates(killed)} of {updates}, '
        f'{time.time() - start:.1f} s after its start', flush=True)
  summaries = glob.glob(os.path.join(killed, 'resume', '*.json'))
  kept = 0
  for path in summaries:
    with open(path) as f:
      kept += json.load(f)['episodes_done']
  print(f'its checkpoints kept {kept:,} of {FLAGS.runs * FLAGS.episodes:,} '
        'episodes', flush=True)
  rerun = _timed(_command(killed, every), env)
  print(f'rerun: {rerun:.1f} s = {rerun / full:.2f} x uninterrupted '
        f'(goal: under 0.5 for a kill at 70%)')
  same = numbers(killed) == numbers(whole) and bool(numbers(whole))
  print('the rerun\'s records equal the uninterrupted ones: '
        + ('yes' if same else 'NO'))
  if not same:
    raise SystemExit(1)


if __name__ == '__main__':
  # Here, not at import: tests/test_resume.py reads `numbers` from this
  # module, beside other modules' flags.
  flags.DEFINE_integer('runs', 4, 'Runs (seeds) of the one job.')
  flags.DEFINE_integer('episodes', 3000, 'Learning episodes per run.')
  flags.DEFINE_float('checkpoint_seconds', 2.0,
                     'Seconds between checkpoints.')
  flags.DEFINE_float('kill_at', 0.7, 'When to SIGKILL, as a share of the '
                     "uninterrupted run's updates.")
  flags.DEFINE_string('workdir', '/tmp/resume_check', 'Scratch folder '
                      '(emptied first).')
  app.run(main)

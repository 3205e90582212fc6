"""What a lost Ray worker costs a sweep: the check a user can repeat
(docs/launcher.md, "Checkpoints on Ray").

    python -m benchmarks.ray_kill [--runs=2] [--episodes=400] [--kill_at=0.5]
        [--port=6395] [--workdir=/tmp/ray_kill]

Starts a Ray cluster of one CPU apart (`ray start --head`, from another
folder, as a user's cluster would be), and runs PPO on reacher3/g as one
job through `python -m launch.run --launcher=ray` twice: uninterrupted
(its wall time T), and with checkpoints to a `file://` URI while a test
SIGKILLs the job's worker process (`ray::run_job`) once its checkpoint
holds `kill_at` of its episodes. Ray retries the task, which resumes from
that checkpoint, and the sweep finishes by itself. Prints T, the killed
sweep's wall time, the time lost (its difference from T) against T, the
episodes the retry restored, and whether its records equal the
uninterrupted ones number for number. Times include each launch's
start-up. tests/test_ray.py runs the same kill, smaller.
"""

import glob
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from absl import app
from absl import flags

from benchmarks.resume_check import numbers  # The numbers a resume keeps.

FLAGS = flags.FLAGS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def start_cluster(port, cwd, num_cpus=1):
  """Starts a Ray head node apart from this process, from `cwd` (its
  workers start there); returns `ray start`'s completed process."""
  env = dict(os.environ, MUJOCO_GL='egl')
  env.pop('RAY_AUTH_MODE', None)
  return subprocess.run(
      ['ray', 'start', '--head', f'--port={port}', f'--num-cpus={num_cpus}',
       '--include-dashboard=false', '--disable-usage-stats'],
      capture_output=True, text=True, check=False, env=env, cwd=cwd)


def stop_cluster():
  subprocess.run(['ray', 'stop', '--force'], capture_output=True,
                 check=False)


def command(workdir, port, runs, episodes, *extra):
  """The sweep: one job of `runs` PPO runs on reacher3/g, on the cluster
  at `port` (None: on this machine, without Ray)."""
  on_ray = ['--launcher=ray', f'--ray_address=127.0.0.1:{port}'] if port else []
  return [sys.executable, '-m', 'launch.run',
          f'--config={ROOT}/configs/reacher3.py',
          '--config.targets=reacher3/g', '--config.methods=ppo',
          f'--config.num_seeds={runs}', f'--config.seeds_per_job={runs}',
          f'--config.episodes={episodes}', *on_ray, f'--workdir={workdir}',
          *extra]


def driver_env():
  # As the README's recipe: the driver sends the cluster's token.
  return dict(os.environ, MUJOCO_GL='egl', RAY_AUTH_MODE='token')


def _worker_pids():
  found = subprocess.run(['pgrep', '-f', '^ray::run_job'],
                         capture_output=True, text=True, check=False)
  return [int(pid) for pid in found.stdout.split()]


def kill_worker_at(store, driver, episodes, timeout=300.0):
  """SIGKILLs the worker running the job once its checkpoint in `store`
  holds at least `episodes` episodes; returns the episodes that checkpoint
  held when it died (read with the worker stopped, so that no newer one is
  written between the reading and the kill).

  Raises:
    RuntimeError: the driver ended, or no such checkpoint came in time.
  """
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  deadline = time.time() + timeout
  while time.time() < deadline:
    if driver.poll() is not None:
      raise RuntimeError(f'the sweep ended first (status {driver.returncode})')
    keys = [n[:-3] for n in store.names()
            if n.endswith('.pt') and not n.startswith('.')]
    found = resume.summary(store, keys[0]) if keys else None
    pids = _worker_pids()
    if found and found['episodes_done'] >= episodes and len(pids) == 1:
      os.kill(pids[0], signal.SIGSTOP)
      held = resume.summary(store, keys[0])['episodes_done']
      os.kill(pids[0], signal.SIGKILL)
      return held
    time.sleep(0.05)
  raise RuntimeError(f'no checkpoint of {episodes} episodes in {timeout} s')


def resumed_from(workdir):
  """{record file: the episodes its job restored from a checkpoint}."""
  out = {}
  for path in sorted(glob.glob(os.path.join(workdir, 'runs', '*.json'))):
    with open(path) as f:
      out[os.path.basename(path)] = json.load(f)['resumed_from_episode']
  return out


def main(argv):
  del argv
  from launch.sweep import storage  # pylint: disable=import-outside-toplevel
  os.makedirs(FLAGS.workdir, exist_ok=True)
  apart = tempfile.mkdtemp(prefix='cluster-', dir=FLAGS.workdir)
  started = start_cluster(FLAGS.port, apart)
  if started.returncode:
    raise SystemExit(f'ray start failed: {started.stderr.strip()[-500:]}')
  try:
    whole = os.path.join(FLAGS.workdir, 'whole')
    start = time.time()
    subprocess.run(command(whole, FLAGS.port, FLAGS.runs, FLAGS.episodes,
                           '--config.checkpoint_seconds=0'),
                   check=True, capture_output=True, env=driver_env(),
                   cwd=apart)
    full = time.time() - start
    killed = os.path.join(FLAGS.workdir, 'killed')
    uri = 'file://' + os.path.join(FLAGS.workdir, 'checkpoints')
    store = storage.open_store(uri)
    start = time.time()
    driver = subprocess.Popen(
        command(killed, FLAGS.port, FLAGS.runs, FLAGS.episodes,
                f'--config.checkpoint_dir={uri}',
                f'--config.checkpoint_seconds={FLAGS.checkpoint_seconds}'),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=driver_env(), cwd=apart)
    held = kill_worker_at(store, driver,
                          int(FLAGS.kill_at * FLAGS.runs * FLAGS.episodes))
    status = driver.wait()
    wall = time.time() - start
  finally:
    stop_cluster()
  print(f'uninterrupted: {full:.1f} s; killed at a checkpoint of {held} of '
        f'{FLAGS.runs * FLAGS.episodes} episodes, finished by itself '
        f'(status {status}) in {wall:.1f} s')
  print(f'time lost to the killed worker: {wall - full:.1f} s = '
        f'{(wall - full) / full:.2f} x the job; restored '
        f'{sorted(resumed_from(killed).values())} episodes; records equal: '
        f'{numbers(killed) == numbers(whole)}')


if __name__ == '__main__':
  flags.DEFINE_integer('runs', 2, 'Runs in the job.')
  flags.DEFINE_integer('episodes', 400, 'Learning episodes per run.')
  flags.DEFINE_float('kill_at', 0.5, 'Kill once the checkpoint holds this '
                     'share of the episodes.')
  flags.DEFINE_float('checkpoint_seconds', 2.0, 'Seconds between checkpoints.')
  flags.DEFINE_integer('port', 6395, "The cluster's port.")
  flags.DEFINE_string('workdir', '/tmp/ray_kill', 'Where the runs go.')
  app.run(main)

"""Ctrl-C and SIGTERM stop a sweep cleanly: every process gone within
seconds, one line, the shell's status, and a rerun that resumes each cut
job from its checkpoint (its record says from which episode) with the
numbers of an uninterrupted sweep."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from tests.test_launch import ROOT, _scores


def _command(workdir):
  # Three jobs of one run each on two workers: when the first finishes,
  # the others are still training.
  # Checkpoints every 0.3 s, so that the stop finds an unfinished job's.
  return [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
          '--config.targets=reacher3/g', '--config.methods=ppo',
          '--config.num_seeds=3', '--config.seeds_per_job=1',
          '--config.num_workers=2', '--config.episodes=40',
          '--config.ppo.rollout_length=32', '--config.ppo.num_envs=2',
          '--config.ppo.update_epochs=1', '--config.checkpoint_seconds=0.3',
          f'--workdir={workdir}']


def _unfinished_checkpoints(workdir):
  """The `.pt`s of jobs whose result is not written yet."""
  return [p for p in (workdir / 'resume').glob('*.pt')
          if not p.name.startswith('.')
          and not (workdir / 'runs' / f'{p.stem}.json').exists()]


def _group_alive(pgid):
  try:
    os.killpg(pgid, 0)
  except ProcessLookupError:
    return False
  return True


def _assert_group_ends(pgid, since):
  """Every process of the group (the driver, its workers, multiprocessing's
  resource tracker) gone within 10 s of `since`."""
  while time.time() < since + 10 and _group_alive(pgid):
    time.sleep(0.1)
  assert not _group_alive(pgid), 'processes left after 10 s'


def _kill_group(driver):
  """Whatever the test's outcome, nothing of the group left running."""
  if _group_alive(driver.pid):
    os.killpg(driver.pid, signal.SIGKILL)
  driver.wait()


@pytest.mark.parametrize('signum, status', [(signal.SIGINT, 130),
                                            (signal.SIGTERM, 143)])
def test_a_signal_to_the_process_group_stops_the_sweep(tmp_path, signum,
                                                       status):
  workdir = tmp_path / 'wd'
  out, err = tmp_path / 'out', tmp_path / 'err'
  # A session of its own: the group a terminal's Ctrl-C would reach (the
  # driver, its workers and multiprocessing's resource tracker).
  with open(out, 'w') as fout, open(err, 'w') as ferr:
    driver = subprocess.Popen(_command(workdir), cwd=ROOT, stdout=fout,
                              stderr=ferr, start_new_session=True,
                              env=dict(os.environ, MUJOCO_GL='egl'))
  try:
    deadline = time.time() + 180
    # A job finished (its partial report written), and another's
    # checkpoint: the stop then keeps a run and part of a job.
    while time.time() < deadline and not (
        'finished' in out.read_text() and (workdir / 'report.md').exists()
        and (workdir / 'resume').is_dir() and _unfinished_checkpoints(workdir)):
      assert driver.poll() is None, err.read_text()
      time.sleep(0.05)
    assert 'finished' in out.read_text(), 'no job finished in 180 s'
    os.killpg(driver.pid, signum)
    sent = time.time()
    driver.wait(timeout=10)
    _assert_group_ends(driver.pid, sent)
  finally:
    _kill_group(driver)
  assert driver.returncode == status
  stderr = err.read_text()
  assert 'Traceback' not in stderr and 'KeyboardInterrupt' not in stderr
  # The progress bar's last state, then one line.
  last = stderr.replace('\r', '\n').strip().splitlines()[-1]
  match = re.fullmatch(rf'interrupted: (\d+) runs? kept in {workdir}, and '
                       r'([\d,]+) of [\d,]+ episodes of \d+ unfinished jobs? '
                       r'in their checkpoints(?:; lost: [\d,]+ episodes? '
                       'since the last checkpoint)?; rerun the same command '
                       'to resume', last)
  assert match, stderr[-500:]
  assert stderr.count('interrupted') == 1
  kept = int(match.group(1))
  assert 1 <= kept < 3
  assert len(list((workdir / 'runs').glob('*.json'))) == kept
  # The report as the finished jobs left it, marked partial; the launch
  # recorded with its end.
  assert (f'**Partial: {kept} of 3 jobs of the running sweep done.**'
          in (workdir / 'report.md').read_text())
  launches = [json.loads(line) for line in
              (workdir / 'sweeps.jsonl').read_text().splitlines()]
  assert [(s['end'], s['jobs']) for s in launches] == [('interrupted', 3)]
  assert not (workdir / 'launch.json').exists()
  # No half-written file: every file in runs/ and checkpoints/ is whole.
  assert not list(workdir.glob('**/.tmp-*'))

  if signum == signal.SIGINT:
    from tests.test_resume import _checkpointed, _resumed_from  # pylint: disable=import-outside-toplevel
    on_disk = {job: s['episodes_done']
               for job, s in _checkpointed(workdir).items()}
    assert on_disk and sum(on_disk.values()) == int(
        match.group(2).replace(',', ''))
    finished = set(_resumed_from(workdir))
    rerun = subprocess.run(_command(workdir), cwd=ROOT, capture_output=True,
                           text=True, check=False,
                           env=dict(os.environ, MUJOCO_GL='egl'))
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    # Its first line names the jobs it resumes and the episodes they keep.
    plural = {1: ''}
    assert (f'{3 - kept} job{plural.get(3 - kept, "s")} to run: '
            f'{len(on_disk)} resumed ({sum(on_disk.values()):,} episodes '
            f'kept), {kept} run{plural.get(kept, "s")} already done'
            in rerun.stdout), rerun.stdout
    # Each job the stop cut short resumed from its checkpoint (a restart
    # would give the same numbers); one it had not started, from nothing.
    resumed = {job: n for job, n in _resumed_from(workdir).items()
               if job not in finished}
    assert resumed == {job: on_disk.get(job, 0) for job in resumed}
    assert any(resumed.values())
    whole = tmp_path / 'whole'
    subprocess.run(_command(whole), cwd=ROOT, capture_output=True,
                   check=True, env=dict(os.environ, MUJOCO_GL='egl'))
    assert _scores(workdir) == _scores(whole)


@pytest.mark.parametrize('delay', [0.3, 1.5])
def test_ctrl_c_during_start_up_is_one_line(tmp_path, delay):
  # Within its first seconds the launcher is still importing torch, MuJoCo
  # and the agents: a Ctrl-C there used to end in a KeyboardInterrupt
  # traceback from whichever import was running, status -2.
  workdir = tmp_path / 'wd'
  driver = subprocess.Popen(_command(workdir), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            env=dict(os.environ, MUJOCO_GL='egl'))
  try:
    time.sleep(delay)
    os.killpg(driver.pid, signal.SIGINT)
    _, stderr = driver.communicate(timeout=30)
    _assert_group_ends(driver.pid, time.time())
  finally:
    _kill_group(driver)
  assert driver.returncode == 130, stderr[-2000:]
  assert 'Traceback' not in stderr and 'KeyboardInterrupt' not in stderr
  # One line: that of the start-up, or the sweep's if it had begun.
  lines = stderr.replace('\r', '\n').strip().splitlines()
  assert lines[-1].startswith('interrupted'), stderr[-500:]
  assert stderr.count('interrupted') == 1
  if lines[-1].startswith('interrupted before'):
    assert len(lines) == 1, stderr
    assert not workdir.exists()

"""A job stopped mid-way resumes from its last checkpoint (launch/sweep/
resume.py): SIGKILLed and rerun, a sweep ends with the numbers of an
uninterrupted one, bit for bit, and each job's record says it restored
the episodes its checkpoint held (a restart would give the same numbers);
a plug-in without the pair restarts and the stop says so; a checkpoint of
another config is refused in one line; `resume.read`'s own refusals, and
a stop between a checkpoint's two files, in process.

Every shipped agent's state is checked in process, at a stop in the middle
of an episode, in tests/test_train_state.py; here the launcher's side, with
real processes and signals.
"""

import glob
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from benchmarks.resume_check import numbers
from tests.test_interrupt import _kill_group
from tests.test_launch import ROOT

# A plug-in built on PPO with a state of its own: a generator that jitters
# its actions. It lists the generator in TRAIN_STATE (docs/plugins.md), so
# a resume that lost it would act otherwise. `NoPair` hides PPO's pair.
PLUGIN = textwrap.dedent('''\
    """Plug-ins for tests/test_resume.py."""
    import numpy as np
    from agents.ppo import PPO


    class Jitter(PPO):
      TRAIN_STATE = PPO.TRAIN_STATE + ('rng',)

      def __init__(self, task, seeds, config=None):
        super().__init__(task, seeds, config)
        self.rng = np.random.default_rng(list(seeds))

      def act(self, obs, deterministic=False):
        actions = super().act(obs, deterministic)
        return actions + 1e-3 * self.rng.standard_normal(actions.shape)


    class NoPair(PPO):
      train_state = load_train_state = None
    ''')


def _command(workdir, methods, *extra):
  return [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
          '--config.targets=reacher3/g', f'--config.methods={methods}',
          '--config.num_seeds=2', '--config.num_workers=2',
          '--config.episodes=150', f'--workdir={workdir}', *extra]


def _env(tmp_path):
  (tmp_path / 'resume_plugins.py').write_text(PLUGIN)
  return dict(os.environ, MUJOCO_GL='egl',
              PYTHONPATH=f'{tmp_path}{os.pathsep}{ROOT}')


def _start(command, tmp_path, env, name):
  out, err = tmp_path / f'{name}.out', tmp_path / f'{name}.err'
  with open(out, 'w') as fout, open(err, 'w') as ferr:
    driver = subprocess.Popen(command, cwd=ROOT, stdout=fout, stderr=ferr,
                              start_new_session=True, env=env)
  return driver, err


def _wait_for(path_glob, driver, err, seconds=240):
  deadline = time.time() + seconds
  while time.time() < deadline and not glob.glob(path_glob):
    assert driver.poll() is None, err.read_text()[-2000:]
    time.sleep(0.1)
  assert glob.glob(path_glob), f'nothing matched {path_glob}'


def _stop(command, tmp_path, env, name, globs, signum=signal.SIGKILL,
          delay=0.0):
  """Starts `command`, waits until a file matches each of `globs`, then
  `delay` seconds more, and sends `signum` to its process group; returns
  (the ended driver, its stderr file)."""
  driver, err = _start(command, tmp_path, env, name)
  try:
    for path_glob in globs:
      _wait_for(str(path_glob), driver, err)
    time.sleep(delay)
    os.killpg(driver.pid, signum)
    driver.wait(timeout=20)
  finally:
    _kill_group(driver)
  return driver, err


# One job each, all training at once (a worker each): the kill falls in
# the middle of every one of them.
METHODS = ('ppo', 'apgt_a0.5', 'ptf', 'ppo_smp', 'resume_plugins:Jitter')


def test_a_sigkilled_sweep_resumes_to_the_uninterruptednumbers(tmp_path):
  env = _env(tmp_path)
  methods = ','.join(METHODS)
  workers = f'--config.num_workers={len(METHODS)}'
  whole, killed = tmp_path / 'whole', tmp_path / 'killed'
  subprocess.run(_command(whole, methods, workers), cwd=ROOT, env=env,
                 check=True, capture_output=True)
  every = [workers, '--config.checkpoint_seconds=0.3']
  # A checkpoint of every job, then a random moment more, so that the kill
  # falls at some update of each, between two checkpoints.
  _stop(_command(killed, methods, *every), tmp_path, env, 'k',
        [killed / 'resume' / f'*__{m.replace(":", "-")}__*.json'
         for m in METHODS], delay=random.uniform(0.0, 1.0))
  assert not list((killed / 'runs').glob('*.json')), 'a job had finished'
  on_disk = _checkpointed(killed)
  assert len(on_disk) == len(METHODS) and all(
      0 < s['episodes_done'] < s['episodes_budget'] for s in on_disk.values())
  rerun = subprocess.run(_command(killed, methods, *every), cwd=ROOT,
                         env=env, capture_output=True, text=True, check=False)
  assert rerun.returncode == 0, rerun.stderr[-2000:]
  # Each job resumed from the checkpoint on disk, not from scratch: the
  # numbers alone cannot tell (a deterministic restart gives the same).
  assert _resumed_from(killed) == {
      job: s['episodes_done'] for job, s in on_disk.items()}
  assert len(numbers(whole)) == len(METHODS)
  assert numbers(killed) == numbers(whole)
  # Both launches recorded, the killed one inferred at the rerun's start,
  # and summed in the report.
  launches = [json.loads(line) for line in
              (killed / 'sweeps.jsonl').read_text().splitlines()]
  assert [(s['end'], s['jobs']) for s in launches] == [
      ('killed', len(METHODS)), ('done', len(METHODS))]
  assert launches[0]['seconds'] > 0
  assert '- launches, summed: 2 (1 done, 1 killed) in ' in (
      killed / 'report.md').read_text()
  # The per-update metrics too, line for line (those of the updates after
  # the checkpoint were dropped and made again).
  for path in (whole / 'metrics').glob('*.jsonl'):
    assert (killed / 'metrics' / path.name).read_text() == path.read_text()
  # A finished workdir holds no checkpoint.
  assert not list((killed / 'resume').iterdir())


def _checkpointed(workdir):
  """{job: its checkpoint's summary} of the checkpoints on disk, as the
  `.pt` holds it (`resume.summary`)."""
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  # Not a write the kill cut short (`.tmp-*`, which pathlib's glob lists).
  store = resume.store_of(str(workdir), {})
  return {p.stem: resume.summary(store, p.stem)
          for p in (workdir / 'resume').glob('*.pt')
          if not p.name.startswith('.')}


def _resumed_from(workdir):
  """{job: the episodes its record says it restored} of finished jobs."""
  return {p.stem: json.loads(p.read_text())['resumed_from_episode']
          for p in (workdir / 'runs').glob('*.json')}


def test_ctrl_c_says_what_the_checkpoints_keep_and_who_restarts(tmp_path):
  env = _env(tmp_path)
  workdir = tmp_path / 'wd'
  command = _command(workdir, 'ppo,resume_plugins:NoPair',
                     '--config.checkpoint_seconds=0.3')
  driver, err = _stop(command, tmp_path, env, 'c',
                      [workdir / 'resume' / '*ppo*.json'], signal.SIGINT)
  assert driver.returncode == 130
  last = err.read_text().replace('\r', '\n').strip().splitlines()[-1]
  match = re.fullmatch(
      rf'interrupted: 0 runs kept in {workdir}, and ([\d,]+) of 300 episodes '
      r'of 1 unfinished job in their checkpoints \(resume_plugins:NoPair: no '
      r'train_state, so its unfinished jobs restart\)(?:; lost: [\d,]+ '
      r'episodes? since the last checkpoint)?; rerun the same command to '
      'resume', last)
  assert match, last
  assert 0 < int(match.group(1).replace(',', '')) < 300
  # Only PPO's job has a checkpoint: the plug-in without the pair writes
  # none, and restarts.
  assert [p.name for p in (workdir / 'resume').glob('*.pt')] == [
      'reacher3_g__ppo__s0-1.pt']
  # The stop's count is the checkpoint's, and the rerun resumes from it;
  # the plug-in without the pair starts afresh.
  on_disk = _checkpointed(workdir)
  assert on_disk['reacher3_g__ppo__s0-1']['episodes_done'] == int(
      match.group(1).replace(',', ''))
  rerun = subprocess.run(command, cwd=ROOT, env=env, capture_output=True,
                         text=True, check=False)
  assert rerun.returncode == 0, rerun.stderr[-2000:]
  assert _resumed_from(workdir) == {
      'reacher3_g__ppo__s0-1': int(match.group(1).replace(',', '')),
      'reacher3_g__resume_plugins-NoPair__s0-1': 0}


def test_a_checkpoint_of_another_config_is_refused_in_one_line(tmp_path):
  env = _env(tmp_path)
  first, other = tmp_path / 'first', tmp_path / 'other'
  every = '--config.checkpoint_seconds=0.3'
  _stop(_command(first, 'ppo', every), tmp_path, env, 'f',
        [first / 'resume' / '*.json'])
  # Another workdir of another learning rate, its job's checkpoint taken
  # from the first: the config it was written under is not this one's.
  lr = '--config.ppo.learning_rate=1e-4'
  subprocess.run(_command(other, 'ppo', lr, '--config.episodes=150',
                          '--config.checkpoint_seconds=0'), cwd=ROOT, env=env,
                 check=True, capture_output=True)
  (other / 'resume').mkdir()
  for path in (first / 'resume').iterdir():
    shutil.copy(path, other / 'resume' / path.name)
  for path in (other / 'runs').glob('*.json'):
    path.unlink()
  proc = subprocess.run(_command(other, 'ppo', lr), cwd=ROOT, env=env,
                        capture_output=True, text=True, check=False)
  assert proc.returncode == 1
  lines = proc.stderr.strip().splitlines()
  assert lines[-1].startswith('error: ') and 'another config' in lines[-1], (
      proc.stderr[-2000:])
  assert 'Traceback' not in proc.stderr


@pytest.mark.parametrize('seconds', ['-1', 'soon'])
def test_a_bad_checkpoint_interval_is_one_line(tmp_path, seconds):
  proc = subprocess.run(
      _command(tmp_path / 'wd', 'ppo', f'--config.checkpoint_seconds={seconds}'),
      cwd=ROOT, env=_env(tmp_path), capture_output=True, text=True,
      check=False)
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  assert 'checkpoint_seconds' in proc.stderr.strip().splitlines()[-1]
  assert not (tmp_path / 'wd').exists()


@pytest.mark.parametrize('flag, key', [
    ('--config.checkpoint_dir=nosuchscheme://bucket/ck', 'checkpoint_dir'),
    ('--config.ray_max_retries=-1', 'ray_max_retries')])
def test_a_bad_checkpoint_dir_or_retry_count_is_one_line(tmp_path, flag, key):
  proc = subprocess.run(
      _command(tmp_path / 'wd', 'ppo', flag), cwd=ROOT, env=_env(tmp_path),
      capture_output=True, text=True, check=False)
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  last = proc.stderr.strip().splitlines()[-1]
  assert last.startswith('error: ') and key in last, proc.stderr[-2000:]
  assert not (tmp_path / 'wd').exists()


@pytest.mark.parametrize('first_with_key', [True, False])
def test_a_resumed_job_keeps_its_tensorboard_curves_whole(tmp_path,
                                                          first_with_key):
  # The events on disk end where the checkpoint does: the rerun goes on
  # from there, every episode once, with the record's values. Turned on
  # only for the rerun, the curves start at the checkpoint's episode.
  pytest.importorskip('tensorboard')
  from tests.test_tensorboard import _scalars  # pylint: disable=import-outside-toplevel
  env = _env(tmp_path)
  workdir = tmp_path / 'wd'
  key = ['--config.tensorboard=True', '--config.checkpoint_seconds=0.3']
  first = key if first_with_key else key[1:]
  _stop(_command(workdir, 'ppo', *first), tmp_path, env, 't',
        [workdir / 'resume' / '*.json'], delay=0.5)
  kept = torch_load_done(workdir)
  rerun = subprocess.run(_command(workdir, 'ppo', *key), cwd=ROOT, env=env,
                         capture_output=True, text=True, check=False)
  assert rerun.returncode == 0, rerun.stderr[-2000:]
  (record_path,) = (workdir / 'runs').glob('*.json')
  record = json.loads(record_path.read_text())
  for k, seed in enumerate(record['seeds']):
    run_dir = workdir / 'tensorboard' / 'reacher3_g' / 'ppo' / f'seed_{seed}'
    assert len(list(run_dir.glob('events.*'))) == (2 if first_with_key else 1)
    success = _scalars(str(run_dir))['episode/success']
    start = 0 if first_with_key else kept[k]
    assert [s for s, _ in success] == list(range(start + 1, 151))
    assert [v for _, v in success] == [float(x)
                                       for x in record['success'][k][start:]]


def torch_load_done(workdir):
  """Each run's learning episodes at the last checkpoint (`done_count`)."""
  import torch  # pylint: disable=import-outside-toplevel
  from agents import train_state  # pylint: disable=import-outside-toplevel
  (path,) = (workdir / 'resume').glob('*.pt')
  loop = train_state.decode(torch.load(path, weights_only=True)['loop'])
  return [int(x) for x in loop['counters']['done_count']]


def test_only_finished_jobs_lose_their_checkpoints(tmp_path):
  # A rerun that trains fewer methods (or batches seeds otherwise) keeps
  # the checkpoints of the jobs it does not run, for the sweep that does.
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  (tmp_path / 'resume').mkdir()
  (tmp_path / 'runs').mkdir()
  for name in ('done.pt', 'done.json', 'other.pt', 'other.json',
               '.tmp-cut.pt'):
    (tmp_path / 'resume' / name).write_text('x')
  (tmp_path / 'runs' / 'done.json').write_text('{}')
  resume.remove_finished(_store(tmp_path), str(tmp_path))
  assert sorted(p.name for p in (tmp_path / 'resume').iterdir()) == [
      'other.json', 'other.pt']


# -- resume.read and write, in process -----------------------------------------

def _job_and_config():
  import types  # pylint: disable=import-outside-toplevel
  from configs import reacher3  # pylint: disable=import-outside-toplevel
  job = types.SimpleNamespace(key='reacher3_g__ppo__s0-1', method='ppo',
                              target='reacher3/g', seeds=(0, 1))
  return job, reacher3.get_config().to_dict()


def _store(workdir):
  """The default checkpoint store of `workdir` (`<workdir>/resume`)."""
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  return resume.store_of(str(workdir), {})


def _checkpoint(workdir, job, config, code, episodes):
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  resume.write(_store(workdir), job, {
      'format': resume.FORMAT, 'job': job.key,
      'config_digest': resume.config_digest(config, job),
      'code_version': code, 'episodes': episodes},
      {'config_digest': resume.config_digest(config, job),
       'episodes_done': episodes, 'episodes_budget': 300})


def test_read_returns_a_checkpoint_of_this_code_and_config(tmp_path):
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  _checkpoint(tmp_path, job, config, 'abc', 17)
  assert resume.read(_store(tmp_path), job, config, 'abc')['episodes'] == 17


def test_read_sets_aside_a_checkpoint_of_other_code(tmp_path, capsys):
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  _checkpoint(tmp_path, job, config, 'abc', 17)
  assert resume.read(_store(tmp_path), job, config, 'def') is None
  assert ('its checkpoint is from code abc, not def; the job restarts'
          in capsys.readouterr().out)
  assert not list((tmp_path / 'resume').iterdir())  # Set aside: removed.


def test_read_refuses_an_unreadable_checkpoint_in_one_line(tmp_path):
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  (tmp_path / 'resume').mkdir()
  pt = tmp_path / 'resume' / f'{job.key}.pt'
  pt.write_bytes(b'not a checkpoint')
  with pytest.raises(ValueError, match='is not a readable checkpoint') as err:
    resume.read(_store(tmp_path), job, config, 'abc')
  assert str(pt) in str(err.value) and '\n' not in str(err.value)


def test_read_refuses_a_pt_of_another_config_without_its_json(tmp_path):
  # The `.json` check before a sweep (`resume.check`) is not what stops it
  # here: the `.json` is gone, and `read` refuses the `.pt` on its own.
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  other = dict(config, ppo=dict(config['ppo'], learning_rate=1e-4))
  _checkpoint(tmp_path, job, other, 'abc', 17)
  (tmp_path / 'resume' / f'{job.key}.json').unlink()
  with pytest.raises(ValueError, match='written under another config'):
    resume.read(_store(tmp_path), job, config, 'abc')


def test_a_stop_says_how_many_episodes_since_the_checkpoints_are_lost(
    tmp_path):
  import io  # pylint: disable=import-outside-toplevel
  import types  # pylint: disable=import-outside-toplevel
  from launch.sweep import driver  # pylint: disable=import-outside-toplevel
  from launch.sweep import progress as progress_lib  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  _checkpoint(tmp_path, job, config, 'abc', 60)  # Of job's 80 so far,
  other = types.SimpleNamespace(key='reacher3_g__ptf__s0-1', seeds=(0, 1))
  progress = progress_lib.Progress([job, other], 150, file=io.StringIO(),
                                   plain=True)
  for key, episodes in ((job.key, 0), (job.key, 80), (other.key, 0),
                        (other.key, 30)):  # and 30 of a job without one.
    progress.add(episodes, 0, key)
  message = driver._stop_message(  # pylint: disable=protected-access
      types.SimpleNamespace(targets=('reacher3/g',)), str(tmp_path), [],
      _store(tmp_path), progress)
  assert message == (
      f'0 runs kept in {tmp_path}, and 60 of 300 episodes of 1 unfinished job '
      'in their checkpoints; lost: 50 episodes since the last checkpoint; '
      'rerun the same command to resume')


def test_a_stop_between_the_two_files_leaves_a_summary_of_the_pt(
    tmp_path, monkeypatch):
  """The `.pt` is written, then its `.json`: a SIGKILL between them (the
  `.json` write never happens) leaves the older `.json`, and the summary
  the stop message and the rerun's first line read is the new `.pt`'s."""
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  _checkpoint(tmp_path, job, config, 'abc', 17)
  js = tmp_path / 'resume' / f'{job.key}.json'
  old = js.read_text()

  from launch.sweep import storage  # pylint: disable=import-outside-toplevel
  write = storage.Directory.write

  def killed(self, name, data):
    if name.endswith('.json'):
      raise KeyboardInterrupt('SIGKILL between the two writes')
    write(self, name, data)
  monkeypatch.setattr(storage.Directory, 'write', killed)
  with pytest.raises(KeyboardInterrupt):
    _checkpoint(tmp_path, job, config, 'abc', 42)
  assert js.read_text() == old and json.loads(old)['episodes_done'] == 17
  assert resume.summary(_store(tmp_path), job.key)['episodes_done'] == 42
  assert resume.kept(_store(tmp_path)) == (1, 42, 300)
  assert resume.read(_store(tmp_path), job, config, 'abc')['episodes'] == 42
  # A `.pt` whose `.json` was never written counts too.
  js.unlink()
  assert resume.kept(_store(tmp_path)) == (1, 42, 300)

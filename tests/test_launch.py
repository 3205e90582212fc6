"""The launcher: a tiny sweep end to end, resume, refusals and bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from configs import reacher3
from launch.sweep import experiment
from launch.sweep import driver as sweep
from launch.scoring import settings
from launch.sweep import workdir as workdir_lib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _tiny(**overrides):
  config = reacher3.get_config()
  config.num_seeds = 2
  config.episodes = 10
  config.num_workers = 1
  config.methods = 'ppo'
  config.ppo.rollout_length = 32
  config.ppo.num_envs = 2
  config.ppo.update_epochs = 2
  for key, value in overrides.items():
    config[key] = value
  return config


def _cli(*args, cwd=ROOT):
  return subprocess.run([sys.executable, '-m', 'launch.run', *args],
                        capture_output=True, text=True, cwd=cwd, check=False,
                        env=dict(os.environ, MUJOCO_GL='egl'))


def _report(workdir):
  with open(os.path.join(workdir, 'report.json')) as f:
    return json.load(f)


# What differs between two launches that trained the same runs: when and how
# long they ran.
PROVENANCE = ('wall_seconds', 'commits', 'commands')


def _scores(workdir):
  """A workdir's report without its provenance: the numbers runs gave."""
  report = _report(workdir)
  report.pop('sweeps')
  report.pop('config')  # The workdir's config: its command names the workdir.
  for r in report['results']:
    for key in PROVENANCE:
      r.pop(key)
  return report


def test_cli_smoke_run_writes_the_report(tmp_path):
  workdir = str(tmp_path / 'wd')
  proc = _cli('--config=configs/reacher3.py', '--config.num_seeds=2',
              '--config.episodes=5', '--config.targets=reacher3/g',
              '--config.methods=ppo,apgt_a0.5,ptf',
              '--config.ppo.rollout_length=16',
              '--config.ppo.update_epochs=1', '--config.ppo.num_envs=2',
              f'--workdir={workdir}')
  assert proc.returncode == 0, proc.stderr[-2000:]
  report = _report(workdir)
  assert report['experiment'] == 'reacher3'
  apgt, result, ptf = report['results']
  assert result['target'] == 'reacher3/g' and result['method'] == 'ppo'
  assert (apgt['method'], ptf['method']) == ('apgt_a0.5', 'ptf')
  for transfer in (apgt, ptf):
    shares = np.array(list(transfer['selection'].values()))  # [S, phases]
    assert sorted(transfer['selection']) == [
        f'reacher2/G{k}' for k in range(1, 5)]
    # Each phase's shares sum to 1 (to 4-decimal rounding), or 0 if no
    # update fell in it.
    assert set(np.round(shares.sum(0), 2)) <= {0.0, 1.0}
    assert shares.sum() > 0
  assert result['num_seeds'] == 2 and result['episodes'] == 5
  assert len(result['phases']['reward']) == 5
  assert len(result['phases']['success']) == 5
  lo, hi = result['final_success']['ci95']
  assert lo <= result['final_success']['iqm'] <= hi
  assert result['env_steps'] > 0 and result['selection'] is None
  # Provenance: the code, the command and the launch that made the runs.
  assert result['commits'] and result['commits'][0][:7].isalnum()
  assert 'launch.run' in result['commands'][0] and result['wall_seconds'] > 0
  (launch,) = report['sweeps']
  assert launch['jobs'] == 3 and launch['runs'] == 6 and launch['seconds'] > 0
  assert '## Provenance' in open(os.path.join(workdir, 'report.md')).read()
  for name in ('report.md', 'curves.png', 'selection.png', 'config.json'):
    assert os.path.getsize(os.path.join(workdir, name)) > 0
  # Three (target, method) pairs for two workers: one job each.
  assert sorted(os.listdir(os.path.join(workdir, 'runs'))) == [
      'reacher3_g__apgt_a0.5__s0-1.json', 'reacher3_g__ppo__s0-1.json',
      'reacher3_g__ptf__s0-1.json']
  with open(os.path.join(workdir, 'metrics', 'reacher3_g__ppo__s0-1.jsonl')
            ) as f:
    lines = [json.loads(line) for line in f]
  assert lines and 'losses/policy' in lines[0]


def test_resume_redoes_only_unfinished_runs(tmp_path):
  full = str(tmp_path / 'full')
  sweep.run(_tiny(), full)
  partial = str(tmp_path / 'partial')
  sweep.run(_tiny(), partial)
  # Simulate a crash that lost one job: its record never got written.
  runs = sorted(os.listdir(os.path.join(partial, 'runs')))
  os.remove(os.path.join(partial, 'runs', runs[0]))
  before = os.path.getmtime(os.path.join(partial, 'runs', runs[1]))
  assert len(experiment.build(_tiny()).pending_jobs(
      workdir_lib.completed_runs(partial))) == 1
  sweep.run(_tiny(), partial)
  assert os.path.getmtime(os.path.join(partial, 'runs', runs[1])) == before
  assert _scores(partial) == _scores(full)
  # Splitting the runs differently (an execution setting) changes nothing.
  split = str(tmp_path / 'split')
  sweep.run(_tiny(seeds_per_job=1), split)
  assert len(os.listdir(os.path.join(split, 'runs'))) == 4
  # Equal within float32 rounding of batched vs single matmuls.
  for a, b in zip(_report(split)['results'], _report(full)['results'],
                  strict=True):
    np.testing.assert_allclose(a['phases']['reward'], b['phases']['reward'],
                               rtol=1e-4)
    assert a['phases']['success'] == b['phases']['success']


def test_different_config_is_refused(tmp_path):
  workdir = str(tmp_path / 'wd')
  sweep.run(_tiny(), workdir)
  with open(os.path.join(workdir, 'config.json')) as f:
    stored = f.read()
  with pytest.raises(ValueError, match='different config.*episodes'):
    sweep.run(_tiny(episodes=11), workdir)
  with open(os.path.join(workdir, 'config.json')) as f:
    assert f.read() == stored
  with pytest.raises(ValueError, match='different config.*ppo'):
    bigger = _tiny()
    bigger.ppo.learning_rate = 3e-4
    sweep.run(bigger, workdir)


def test_more_methods_or_seeds_extend_a_sweep(tmp_path):
  workdir = str(tmp_path / 'wd')
  sweep.run(_tiny(targets='reacher3/g'), workdir)
  first = sorted(os.listdir(os.path.join(workdir, 'runs')))
  sweep.run(_tiny(targets='reacher3/g', num_seeds=3), workdir)
  runs = sorted(os.listdir(os.path.join(workdir, 'runs')))
  assert set(first) < set(runs) and 'reacher3_g__ppo__s2-2.json' in runs
  (result,) = _report(workdir)['results']
  assert result['num_seeds'] == 3


@pytest.mark.parametrize('override,message', [
    (['--config.methods=ppo,nope'], "Unknown method 'nope'"),
    (['--config.targets=reacher3/h'], "Unknown task 'h'"),
    (['--config.targets=reacher0/g'], "Domain 'reacher0' has 0 links"),
    (['--config.sources=nope4/G1'], "Unknown domain 'nope4'"),
    (['--config.num_seeds=0'], 'num_seeds must be an integer >= 1'),
    (['--config.episodes=0'], 'episodes must be an integer >= 1'),
    (['--config.methods=apgt_a2'], 'alpha must be in [0, 1]'),
    (['--config.methods='], 'methods is empty'),
    # Nested values are checked before anything is written, too.
    (['--config.methods=apgt_a0.5', '--config.apgt.advantage=onestep'],
     "apgt_a0.5 on reacher3/g: advantage must be 'gae' or 'one_step'"),
    (['--config.methods=apgt_a0.5', '--config.apgt.archive_size=0'],
     'archive_size must be an integer >= 1'),
    (['--config.ppo.num_envs=0'], 'PPOConfig.num_envs must be an integer'),
    (['--config.methods=ptf', '--config.ptf.memory_size=0'],
     'memory_size must be an integer >= 1'),
])
def test_bad_input_is_one_line(tmp_path, override, message):
  workdir = tmp_path / 'wd'
  proc = _cli('--config=configs/reacher3.py', *override, f'--workdir={workdir}')
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  assert message in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert not workdir.exists()  # Nothing half-written.


@pytest.mark.parametrize('args,message', [
    (['--config=configs/nope.py'], 'nope.py'),
    (['--config=configs/nope.py', '--config.num_seeds=1'], 'nope.py'),
    (['--config=configs/reacher3.py', '--config.nope=1'],
     'unknown config key nope'),
    (['--config=configs/reacher3.py', '--config.num_seed=1'],
     'unknown config key num_seed; did you mean num_seeds?'),
    (['--config=configs/reacher3.py', '--config.num_seeds=x'], 'num_seeds'),
])
def test_bad_config_file_or_key(args, message):
  proc = _cli(*args)
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  assert message in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr


def test_unwritable_workdir(tmp_path):
  blocker = tmp_path / 'file'
  blocker.write_text('x')
  with pytest.raises(ValueError, match='not writable'):
    sweep.run(_tiny(), str(blocker / 'wd'))


# With the docs' commands, which stop every Ray on the machine (xdist).
@pytest.mark.xdist_group('ray')
def test_ray_launcher_matches_local(tmp_path):
  pytest.importorskip('ray')
  local = str(tmp_path / 'local')
  sweep.run(_tiny(num_workers=2), local)
  on_ray = str(tmp_path / 'ray')
  sweep.run(_tiny(num_workers=2), on_ray, launcher='ray')
  assert _scores(on_ray) == _scores(local)


def test_longest_jobs_start_first():
  jobs = [experiment.Job(t, m, tuple(range(n)))
          for t, m, n in (('reacher3/g', 'ppo', 20), ('insert4/g', 'ptf', 20),
                          ('insert4/g', 'ppo', 20), ('insert4/g', 'ppo', 5),
                          ('insert8/g', 'apgt_a0.5', 20))]
  order = sorted(jobs, key=lambda j: j.estimated_cost, reverse=True)
  assert [(j.target, j.method, len(j.seeds)) for j in order] == [
      ('insert4/g', 'ptf', 20), ('insert8/g', 'apgt_a0.5', 20),
      ('insert4/g', 'ppo', 20), ('reacher3/g', 'ppo', 20),
      ('insert4/g', 'ppo', 5)]


def test_ppo_on_each_network_runs_first_then_the_longest():
  config = _tiny(methods='apgt_a0.5,ptf,ppo_smp,ppo,apgt_a0.5@smp',
                 targets='reacher3/g,insert4/g')
  order = [(j.target, j.method) for j in
           experiment.build(config).pending_jobs(set())]
  ppo = [m for _, m in order[:4]]
  assert sorted(ppo) == ['ppo', 'ppo', 'ppo_smp', 'ppo_smp'], order
  rest = experiment.build(config).pending_jobs(set())[4:]
  assert [j.estimated_cost for j in rest] == sorted(
      (j.estimated_cost for j in rest), reverse=True)


def test_evaluate_cli(tmp_path):
  workdir = str(tmp_path / 'wd')
  sweep.run(_tiny(methods='ppo,apgt_a0.5'), workdir)
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.evaluate', workdir, '--episodes=10'],
      capture_output=True, text=True, cwd=ROOT, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-2000:]
  with open(os.path.join(workdir, 'evaluation.json')) as f:
    rows = json.load(f)['results']
  assert [(r['target'], r['method']) for r in rows] == [
      ('reacher3/g', 'apgt_a0.5'), ('reacher3/g', 'ppo'),
      ('reacher3/g_prime', 'apgt_a0.5'), ('reacher3/g_prime', 'ppo')]
  for r in rows:
    assert r['seeds'] == [0, 1] and len(r['success']) == 2
    assert all(0 <= s <= 1 for s in r['success'])
    assert r['ci95'][0] <= r['iqm'] <= r['ci95'][1]
  assert '| reacher3/g | ppo | 2 |' in proc.stdout
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.evaluate', str(tmp_path)],
      capture_output=True, text=True, cwd=ROOT, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  assert 'holds no checkpoints' in proc.stderr


def test_a_workdir_made_before_the_newer_keys_still_resumes():
  # Every key added since workdirs were first written, dropped from today's
  # default config, is put back by the legacy values: they are the defaults
  # (except where a protocol or fix changed a default on purpose).
  new = workdir_lib.plain(reacher3.get_config())
  old = json.loads(json.dumps(new))
  changed_on_purpose = {'protocol', 'apgt', 'ptf', 'ppo'}
  for key, value in settings.LEGACY.items():
    if key in changed_on_purpose:
      continue
    if isinstance(value, dict):
      for sub in value:
        old[key].pop(sub)
      if not old[key]:
        old.pop(key)
    else:
      old.pop(key)
  old['ppo'].pop('loop')
  old['ppo'].pop('policy_head')
  result = settings.result_config
  assert result(old) == result(new)


def test_a_cell_is_one_job_however_few_cells_a_sweep_has():
  # A cell rerun by hand (one target, one method) batches its runs as the
  # ten-method sweep that made the reference did: one job of all its seeds,
  # never split to fill idle workers (runs batched otherwise agree only up
  # to float32 rounding, which training amplifies).
  one_cell = experiment.build(_tiny(targets='reacher3/g', num_seeds=20,
                                    num_workers=2))
  jobs = one_cell.pending_jobs(set())
  assert [len(j.seeds) for j in jobs] == [20]
  many = experiment.build(_tiny(num_seeds=20, num_workers=2,
                                methods='ppo,apgt_a0.5'))
  assert [len(j.seeds) for j in many.pending_jobs(set())] == [20] * 4
  # Split only when asked.
  split = experiment.build(_tiny(targets='reacher3/g', num_seeds=20,
                                 num_workers=2, seeds_per_job=5))
  assert [len(j.seeds) for j in split.pending_jobs(set())] == [5] * 4

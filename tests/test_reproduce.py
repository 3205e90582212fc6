"""launch.reproduce: one cell of a report rerun from its recorded command
and checked bit for bit, on a tiny real sweep."""

import json
import os
import subprocess
import sys

import pytest

from launch import reproduce
from tests.test_launch import ROOT, _cli, _report

TINY = ('--config=configs/reacher3.py', '--config.num_seeds=2',
        '--config.episodes=10', '--config.ppo.rollout_length=16',
        '--config.ppo.num_envs=2', '--config.methods=ppo,apgt_a0.5')


def _reproduce(*args):
  return subprocess.run([sys.executable, '-m', 'launch.reproduce', *args],
                        capture_output=True, text=True, cwd=ROOT, check=False,
                        env=dict(os.environ, MUJOCO_GL='egl'))


def test_rerun_command_keeps_the_settings_and_restricts_the_cell():
  entry = {'num_seeds': 20, 'job_seeds': [list(range(10)),
                                          list(range(10, 20))], 'commands': [
      'python -m launch.run --config=a.py --workdir=old',
      'MUJOCO_GL=egl python -m launch.run --config=configs/reacher3.py '
      '--config.methods=ppo,ptf --config.apgt.source_constants=clip '
      '--workdir=/x/y --config.num_seeds=3']}
  env, argv = reproduce.rerun_command(entry, 'reacher3/g', 'ptf', '/tmp/w')
  assert env == {'MUJOCO_GL': 'egl'}
  assert argv[1:] == ['-m', 'launch.run', '--config=configs/reacher3.py',
                      '--config.apgt.source_constants=clip',
                      '--config.targets=reacher3/g', '--config.methods=ptf',
                      '--config.num_seeds=20', '--config.seed_offset=0',
                      '--config.seeds_per_job=10', '--workdir=/tmp/w']
  with pytest.raises(ValueError, match='which no seeds_per_job repeats'):
    reproduce.rerun_command(dict(entry, job_seeds=[[0], [1, 2]]), 'reacher3/g',
                            'ptf', '/tmp/w')
  with pytest.raises(ValueError, match='records no launch.run command'):
    reproduce.rerun_command({'num_seeds': 1}, 't', 'm', 'w')


def test_differences_ignore_provenance_only():
  a = {'phases': [1.0, 2.0], 'wall_seconds': 3.0, 'commits': ['x']}
  assert reproduce.differences(a, dict(a, wall_seconds=9.0)) == []
  assert reproduce.differences(a, dict(a, phases=[1.0, 2.0000001])) == [
      'phases']
  assert reproduce.differences(a, {'wall_seconds': 3.0}) == ['phases']
  nan = {'phases': [float('nan')]}
  assert reproduce.differences(nan, {'phases': [float('nan')]}) == []
  with pytest.raises(ValueError, match='No cell t:m in the report; it holds '
                     'reacher3/g:ppo'):
    reproduce.entry_of({'results': [{'target': 'reacher3/g',
                                     'method': 'ppo'}]}, 't', 'm')


def test_a_cell_of_a_tiny_sweep_reproduces_and_a_changed_one_does_not(
    tmp_path):
  workdir = str(tmp_path / 'wd')
  proc = _cli(*TINY, '--config.targets=reacher3/g,reacher3/g_prime',
              f'--workdir={workdir}')
  assert proc.returncode == 0, proc.stderr[-2000:]
  report = os.path.join(workdir, 'report.json')
  proc = _reproduce(report, '--target=reacher3/g_prime',
                    '--method=apgt_a0.5', f'--workdir={tmp_path / "again"}')
  assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
  assert 'reproduces bit for bit (2 runs' in proc.stdout
  # The rerun trained that cell alone.
  assert [(r['target'], r['method']) for r in _report(
      str(tmp_path / 'again'))['results']] == [('reacher3/g_prime',
                                                 'apgt_a0.5')]
  # A reference whose numbers were edited does not reproduce.
  data = _report(workdir)
  for r in data['results']:
    if r['method'] == 'ppo' and r['target'] == 'reacher3/g':
      r['env_steps'] += 1
  edited = tmp_path / 'edited.json'
  edited.write_text(json.dumps(data))
  proc = _reproduce(str(edited), '--target=reacher3/g', '--method=ppo',
                    f'--workdir={tmp_path / "third"}')
  assert proc.returncode == 1
  assert 'does NOT reproduce: env_steps differ' in proc.stdout
  proc = _reproduce(report, '--target=nope/g', '--method=ppo')
  assert proc.returncode == 1 and proc.stderr.startswith('error: No cell')
  assert 'Traceback' not in proc.stderr

"""launch.reproduce: one cell of a report rerun from its recorded command
and checked bit for bit on a tiny real sweep; where the machines differ,
judged statistically, on hand-made entries."""

import glob
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from launch.sweep import machine
from launch.sweep import reproduce
from tests.test_launch import ROOT, _cli, _report

TINY = ('--config=configs/reacher3.py', '--config.num_seeds=2',
        '--config.episodes=10', '--config.ppo.rollout_length=16',
        '--config.ppo.update_epochs=1',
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
  # Every record, and so every entry, holds the machine its bits came from.
  here = machine.info()
  assert set(here) == {'cpu', 'cpu_capability', 'torch', 'numpy', 'mujoco',
                       'dm_control'}
  assert 'unknown' not in (here['cpu_capability'], here['torch'])
  for path in glob.glob(os.path.join(workdir, 'runs', '*.json')):
    with open(path) as f:
      assert json.load(f)['machine'] == here
  assert all(r['machines'] == [here] for r in _report(workdir)['results'])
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
  # A reference made on another CPU capability is judged statistically,
  # which a rerun that matches bit for bit passes all the same.
  data = _report(workdir)
  for r in data['results']:
    r['machines'] = [dict(here, cpu_capability='AVX512_FAKE')]
  other = tmp_path / 'other_cpu.json'
  other.write_text(json.dumps(data))
  proc = _reproduce(str(other), '--target=reacher3/g', '--method=ppo',
                    f'--workdir={tmp_path / "fourth"}')
  assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
  assert (f'machine: cpu capability AVX512_FAKE vs '
          f'{here["cpu_capability"]}; bits are promised only') in proc.stdout
  assert 'reproduces bit for bit (2 runs' in proc.stdout
  proc = _reproduce(report, '--target=reacher3/g', '--method=ppo',
                    '--judge=maybe')
  assert proc.returncode == 1 and proc.stderr.startswith(
      'error: --judge=maybe; valid: auto, bits, stats.')
  proc = _reproduce(report, '--target=nope/g', '--method=ppo')
  assert proc.returncode == 1 and proc.stderr.startswith('error: No cell')
  assert 'Traceback' not in proc.stderr


AVX2 = {'cpu': 'AMD EPYC', 'cpu_capability': 'AVX2', 'torch': '2.13.0+cpu',
        'numpy': '2.4.6', 'mujoco': '4.0.1', 'dm_control': '1.0.52'}


def _entry(success_per_run, seeds=None, machines=None, **overrides):
  """A report entry with these per-run phase success ([runs][5])."""
  per_run = np.asarray(success_per_run, float)
  seeds = list(range(len(per_run))) if seeds is None else seeds
  entry = {'target': 'reacher3/g_prime', 'method': 'ppo',
           'num_seeds': len(per_run), 'episodes': 1000, 'time_limit': 10.0,
           'protocol': 'paper', 'budget_unit': 'episodes',
           'env_steps': 123456, 'job_seeds': [seeds],
           'phases': {'success': per_run.mean(0).tolist(),
                      'success_per_run': per_run.tolist()},
           'final_success': {'per_run': per_run[:, -1].tolist()},
           'source_sha256': {}, 'machines': machines or [AVX2]}
  entry.update(overrides)
  return entry


def _reference_and_noise(runs=20):
  rng = np.random.default_rng(3)
  reference = rng.uniform(0.2, 0.8, (runs, 5))
  # Noise of mean exactly 0 per phase: half the runs up, half down.
  half = rng.uniform(0.0, 0.02, (runs // 2, 5))
  return reference, np.concatenate([half, -half])


def test_a_rerun_within_noise_passes_and_a_shifted_phase_fails():
  reference, noise = _reference_and_noise()
  ok, lines = reproduce.statistical_verdict(_entry(reference),
                                            _entry(reference + noise))
  assert ok, lines
  assert [line.split(':')[0].strip() for line in lines] == [
      reproduce.phase_name(p) for p in range(5)]
  shifted = reference + noise
  shifted[:, 2] += 0.3
  ok, lines = reproduce.statistical_verdict(_entry(reference),
                                            _entry(shifted))
  assert not ok
  assert lines[2].startswith('  phase 3 (to 60%): +0.300 [+0.2')
  assert lines[-1] == 'the 99% interval excludes 0 in phase 3 (to 60%).'
  # The difference is rerun minus reference.
  rows = reproduce.phase_differences(_entry(shifted), _entry(reference))
  assert rows[2][1] == pytest.approx(-0.3) and rows[2][3] < 0
  assert all(lo <= 0 <= hi for p, _, lo, hi in rows if p != 2)


def test_the_statistical_judge_pairs_by_seed_and_checks_the_setup():
  reference, noise = _reference_and_noise()
  # Runs k of both must share a seed.
  with pytest.raises(ValueError, match='under one seed'):
    reproduce.phase_differences(_entry(reference),
                                _entry(reference, seeds=list(range(1, 21))))
  ok, lines = reproduce.statistical_verdict(
      _entry(reference), _entry(reference + noise, episodes=999,
                                source_sha256={'s': 'x'}))
  assert not ok and lines == [
      "the cell's setup differs: episodes, source_sha256."]
  ok, lines = reproduce.statistical_verdict(_entry(reference[:2]),
                                            _entry(reference[:2]))
  assert not ok and lines == [
      'too few runs to judge statistically (2; need 5).']
  with pytest.raises(ValueError, match='no per-run success per phase'):
    bare = _entry(reference)
    del bare['phases']['success_per_run']
    reproduce.phase_differences(bare, _entry(reference))


def test_the_machines_decide_the_judgement():
  same = _entry([[0.5] * 5] * 5)
  avx512 = dict(same, machines=[dict(AVX2, cpu='Intel Xeon',
                                     cpu_capability='AVX512')])
  # The same capability and versions: bits, whatever the CPU's name.
  assert reproduce.judgement(same, dict(same, machines=[
      dict(AVX2, cpu='Other AVX2 CPU')])) == ('bits', None)
  judge, why = reproduce.judgement(avx512, same)
  assert judge == 'stats'
  assert why.startswith('machine: cpu capability AVX512 vs AVX2; ')
  newer = dict(same, machines=[dict(AVX2, torch='2.14.0', numpy='2.5.0')])
  assert reproduce.judgement(same, newer)[1].startswith(
      'machine: torch 2.13.0+cpu vs 2.14.0; numpy 2.4.6 vs 2.5.0; ')
  # The shipped references record none: cannot tell, so statistics.
  old = {k: v for k, v in same.items() if k != 'machines'}
  judge, why = reproduce.judgement(old, same)
  assert judge == 'stats' and why.startswith(
      'machine: the reference records no machine; ')
  assert machine.differences([AVX2, dict(AVX2, cpu_capability='AVX512')],
                             [AVX2]) == ['the reference ran on 2 machines']
  assert machine.differences([None], [dict(AVX2, mujoco='unknown')]) == [
      "the reference's machine is not fully known",
      "the rerun's machine is not fully known"]
  # Either judgement can be forced.
  assert reproduce.judgement(avx512, same, 'bits')[0] == 'bits'
  assert reproduce.judgement(same, same, 'stats') == (
      'stats', 'judging statistically (--judge=stats).')
  with pytest.raises(ValueError, match='valid: auto, bits, stats'):
    reproduce.judgement(same, same, 'exact')


def test_cpu_model_reads_cpuinfo_or_falls_back(tmp_path):
  cpuinfo = tmp_path / 'cpuinfo'
  cpuinfo.write_text('processor\t: 0\nmodel name\t: AMD EPYC 7B13\n')
  assert machine.cpu_model(str(cpuinfo)) == 'AMD EPYC 7B13'
  assert machine.cpu_model(str(tmp_path / 'none'))  # platform's, or unknown.

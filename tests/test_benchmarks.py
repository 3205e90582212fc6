"""The profile benchmark runs and prints every part (no timing asserted)."""

import os
import subprocess
import sys

from tests.test_launch import ROOT


def test_profile_prints_every_part_and_its_limit():
  proc = subprocess.run(
      [sys.executable, '-m', 'benchmarks.profile',
       '--config=configs/reacher3.py', '--config.num_seeds=2',
       '--config.episodes=4', '--config.ppo.rollout_length=16',
       '--config.ppo.num_envs=2', '--method=apgt_a0.5'],
      capture_output=True, text=True, cwd=ROOT, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-3000:]
  out = proc.stdout
  assert 'reacher3/g apgt_a0.5: 2 runs x 2 envs, 4 episodes' in out
  for part in ('physics', 'simulation overhead', '| act |', '| update |',
               'launcher', '- report', 'Python start-up', '| total |',
               'bare `mj_step` loop', 'of which matmuls', 'peak memory'):
    assert part in out, part


def test_attention_forms_agree_and_are_printed():
  from benchmarks import attention  # pylint: disable=import-outside-toplevel
  import torch  # pylint: disable=import-outside-toplevel
  qkv = torch.randn(2, 3, 5, 3, 2, 4, generator=torch.Generator().manual_seed(
      1), requires_grad=True)
  _, ref_out, ref_grad = attention.run_form(attention.sdpa, qkv)
  for form in (attention.matmul, attention.broadcast):
    _, out, grad = attention.run_form(form, qkv)
    assert torch.allclose(out, ref_out, atol=1e-5)
    assert torch.allclose(grad, ref_grad, atol=1e-5)
  proc = subprocess.run(
      [sys.executable, '-m', 'benchmarks.attention', '--runs=2',
       '--states=4', '--repeats=1'],
      capture_output=True, text=True, cwd=ROOT, check=False)
  assert proc.returncode == 0, proc.stderr[-3000:]
  for name in ('sdpa', 'matmul', 'broadcast'):
    assert f'  {name}' in proc.stdout and 'x sdpa' in proc.stdout, name


def test_cost_measures_each_method_against_ppo_in_one_run():
  """benchmarks/cost.py at a tiny slice: every method named with its
  network, PPO the unit, the steps of each slice counted (no time is
  asserted beyond being positive)."""
  from benchmarks import cost  # pylint: disable=import-outside-toplevel
  lines = []
  got = cost.measure('paper', ['apgt_a0.5@smp', 'ppo@mlp_sharedstd'],
                     updates=1, rounds=2, report=lines.append, runs=2)
  assert set(got) == {'ppo', 'apgt_a0.5@smp', 'ppo@mlp_sharedstd'}
  assert got['ppo']['ratio'] == 1.0
  assert all(m['seconds_per_1k_steps'] > 0 for m in got.values())
  # Two interleaved rounds, each method right after a PPO slice of its own,
  # each round in another order.
  assert len(lines) == 8
  assert [line.split(':')[0].split()[-1] for line in lines] == [
      'ppo', 'apgt_a0.5@smp', 'ppo', 'ppo@mlp_sharedstd',
      'ppo', 'ppo@mlp_sharedstd', 'ppo', 'apgt_a0.5@smp']
  # One update of 2 runs x 8 envs x 128 steps.
  assert '2,048 env steps' in lines[0]


def test_checkpoint_cost_prints_each_method():
  proc = subprocess.run(
      [sys.executable, '-m', 'benchmarks.checkpoint_cost', '--runs=2',
       '--updates=1', '--methods=ppo,ptf', '--task=reacher3/g'],
      capture_output=True, text=True, cwd=ROOT, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-2000:]
  lines = proc.stdout.splitlines()
  assert lines[0] == 'reacher3/g, 2 runs, after 1 updates'
  assert [line.split(':')[0] for line in lines[1:]] == ['ppo', 'ptf']
  assert all(' MB, ' in line and 'x one update' in line for line in lines[1:])

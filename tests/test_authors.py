"""The `authors` protocol: the PTF authors' PPO loop (segments of at most M
steps or to an episode's end, n-step targets, one step), its per-run Adam,
the budget counted in updates, and batched runs equal to runs alone."""

import os
import subprocess
import sys

import numpy as np
import pytest
import torch

import agents
import hetero_suite
from agents import core
from agents import loop
from agents import networks
from agents.apgt import selection
from agents.ppo import PPOConfig
from agents.sources import SourceModel
from configs import protocols
from configs import reacher3
from tests.test_launch import ROOT

AUTHORS = {k.split('.', 1)[1]: v for k, v in protocols.PROTOCOLS['authors']
           .items()}
SOURCES = [(f'reacher2/G{k}', os.path.join(ROOT, 'baselines', 'sources',
                                           'paper', f'reacher2_G{k}.pt'))
           for k in range(1, 5)]


def _agent(seeds, config=None, task='reacher2/g'):
  domain, goal = task.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, seeds, 1)
  info = agents.TaskInfo(task, venv.state_spec.names, venv.action_spec.names)
  return venv, agents.make('ppo', info, seeds, dict(AUTHORS, **(config or {})))


def test_run_adam_is_adam_for_the_runs_it_steps():
  torch.manual_seed(0)
  w = torch.randn(3, 4, 2, requires_grad=True)
  reference = w.detach()[1:2].clone().requires_grad_()
  ours = networks.RunAdam([w], lr=1e-2, eps=1e-5)
  theirs = torch.optim.Adam([reference], lr=1e-2, eps=1e-5)
  untouched = w.detach()[0].clone()
  for k in range(5):
    g = torch.randn(3, 4, 2)
    w.grad = g.clone()
    reference.grad = g[1:2].clone()
    # Run 0 never steps, run 1 always, run 2 every other time.
    ours.step(torch.tensor([False, True, k % 2 == 0]))
    theirs.step()
  torch.testing.assert_close(w.detach()[1:2], reference.detach())
  assert torch.equal(w.detach()[0], untouched)
  assert torch.equal(ours.exp_avg[0][0], torch.zeros(4, 2))
  assert ours.steps.tolist() == [0.0, 5.0, 3.0]


def _step(agent, venv, obs, terminated=None):
  """One control step with chosen episode ends; returns the next obs."""
  actions = agent.act(obs)
  next_obs, reward, term, trunc, info = venv.step(actions.reshape(-1, 2))
  term = term if terminated is None else np.asarray(terminated)
  next_obs = next_obs.reshape(agent.num_seeds, 1, -1)
  agent.observe(core.Transition(
      obs=obs, actions=actions, reward=reward.reshape(-1, 1),
      terminated=term.reshape(-1, 1), truncated=np.zeros((2, 1), bool),
      next_obs=next_obs,
      final_obs=info['final_observation'].reshape(agent.num_seeds, 1, -1)))
  return next_obs, reward


def test_segments_end_at_m_steps_or_an_episode_end_with_n_step_targets():
  gamma = 0.9
  venv, agent = _agent([0, 1], {'rollout_length': 3, 'gamma': gamma})
  obs = venv.reset().reshape(2, 1, -1)
  seen, rewards = [obs], []
  for terminated in ([False, False], [False, True]):
    obs, r = _step(agent, venv, obs, terminated)
    seen.append(obs)
    rewards.append(r)
  # Run 1's episode ended at its second step: its segment is ready, run
  # 0's (2 of M = 3 steps) is not.
  assert agent._seg_ready.tolist() == [False, True]  # pylint: disable=protected-access
  v = [agent.value(o) for o in seen]
  _, returns = agent.advantages(agent.rollout())
  # Run 1: R_1 = r_1 (terminal), R_0 = r_0 + gamma r_1; nothing bootstraps.
  np.testing.assert_allclose(returns[:2, 1, 0], [
      rewards[0][1] + gamma * rewards[1][1], rewards[1][1]], rtol=1e-6)
  np.testing.assert_array_equal(returns[2:, 1, 0], 0.0)  # Past its end.
  before = [p.detach()[0].clone() for p in agent.parameters()]
  agent.update()
  # Run 0 did not update: its parameters are as they were.
  for p, b in zip(agent.parameters(), before, strict=True):
    assert torch.equal(p.detach()[0], b)
  assert agent.num_updates.tolist() == [0, 1]
  obs, r = _step(agent, venv, obs, [False, False])
  rewards.append(r)
  assert agent._seg_ready.tolist() == [True, False]  # pylint: disable=protected-access
  rollout = agent.rollout()
  advantages, returns = agent.advantages(rollout)
  # Run 0, a full segment: discounted rewards, then gamma^3 V(s_3).
  r0 = [x[0] for x in rewards]
  v3 = agent.value(obs)[0, 0]
  expected = [r0[0] + gamma * r0[1] + gamma ** 2 * r0[2] + gamma ** 3 * v3,
              r0[1] + gamma * r0[2] + gamma ** 2 * v3, r0[2] + gamma * v3]
  np.testing.assert_allclose(returns[:, 0, 0], expected, rtol=1e-6)
  # The advantage is the return minus V(s), not standardised.
  np.testing.assert_allclose(advantages[:, 0, 0],
                             returns[:, 0, 0] - rollout.values[:, 0, 0])
  np.testing.assert_allclose(rollout.values[:2, 0, 0],
                             [v[0][0, 0], v[1][0, 0]], rtol=1e-6)


@pytest.mark.parametrize('budget_unit', ['episodes', 'updates'])
def test_batched_runs_equal_runs_alone(budget_unit):
  venv, together = _agent([0, 5, 9])
  log_together = loop.train(together, venv, 3, 8, budget_unit=budget_unit)
  venv, alone = _agent([5])
  log_alone = loop.train(alone, venv, 1, 8, budget_unit=budget_unit)
  assert alone.num_updates[0] >= 8
  assert together.num_updates[1] == alone.num_updates[0]
  np.testing.assert_allclose(log_together.returns[1], log_alone.returns[0],
                             rtol=1e-5)
  np.testing.assert_array_equal(log_together.lengths[1], log_alone.lengths[0])
  for a, b in zip(together.parameters(), alone.parameters(), strict=True):
    torch.testing.assert_close(a[1], b[0], rtol=1e-4, atol=1e-5)


def test_budget_in_updates_gives_each_update_its_episode():
  venv, agent = _agent([0, 1], {'rollout_length': 32})
  log = loop.train(agent, venv, 2, 10, budget_unit='updates')
  assert agent.num_updates.tolist() == [10, 10]
  for r in range(2):
    # Episodes of 100 steps, an update every 32 steps or at the episode's
    # end: 4 updates per episode (32 + 32 + 32 + 4) until one succeeds.
    lengths = log.lengths[r]
    assert (lengths > 0).all()
    blocks = np.split(lengths, np.flatnonzero(np.diff(lengths)) + 1)
    for block in blocks[:-1]:
      assert len(block) == -(-block[0] // 32)
  with pytest.raises(ValueError, match="'updates' needs one env per run"):
    venv2 = hetero_suite.VectorEnv.for_seeds('reacher2', 'g', [0], 2)
    loop.train(agents.make('ppo', agent.task, [0], {'num_envs': 2}), venv2,
               1, 3, budget_unit='updates')


def test_tanh_softplus_head_and_bad_loop_settings():
  venv, agent = _agent([0])
  obs = venv.reset().reshape(1, 1, -1)
  mean, log_std = agent.policy(obs)
  assert mean.shape == log_std.shape == (1, 1, 2)
  assert (mean.abs() < 1).all()
  # The head starts near 0: std softplus(0) = log 2.
  np.testing.assert_allclose(log_std.exp().numpy(), np.log(2), atol=0.05)
  with pytest.raises(ValueError, match="num_envs must be 1 with loop "
                     "'segments'"):
    PPOConfig(loop='segments', num_envs=2)
  with pytest.raises(ValueError, match="loop must be one of rollout, "
                     "segments, got 'nope'"):
    PPOConfig(loop='nope')
  with pytest.raises(ValueError, match="Kickstart runs on PPO's 'rollout' "
                     'loop'):
    agents.make('kickstart', agent.task, [0], dict(AUTHORS), sources=SOURCES)


def test_authors_config_runs_and_is_recorded(tmp_path):
  config = reacher3.get_config('authors')
  assert config.methods == 'ppo,apgt_a0.25,apgt_a0.5,apgt_a0.75,apgt_a1,ptf'
  assert config.ppo.loop == 'segments'
  workdir = tmp_path / 'wd'
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py:'
       'authors', '--config.num_seeds=2', '--config.episodes=4',
       '--config.targets=reacher3/g', '--config.budget_unit=updates',
       '--config.methods=ppo,apgt_a0.5,ptf',
       '--config.ppo.rollout_length=64', f'--workdir={workdir}'],
      capture_output=True, text=True, cwd=ROOT, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-2000:]
  import json  # pylint: disable=import-outside-toplevel
  entries = json.loads((workdir / 'report.json').read_text())['results']
  assert {e['protocol'] for e in entries} == {'authors'}
  assert {e['budget_unit'] for e in entries} == {'updates'}
  (apgt,) = [e for e in entries if e['method'] == 'apgt_a0.5']
  # Every update of every run chose one source: the shares sum to 1.
  shares = np.array(list(apgt['selection'].values()))
  np.testing.assert_allclose(shares.sum(0)[shares.sum(0) > 0], 1.0)
  # A value the protocol fixes cannot be overridden under its name.
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py:'
       'authors', '--config.ppo.ent_coef=0.0', f'--workdir={workdir}2'],
      capture_output=True, text=True, cwd=ROOT, check=False)
  assert proc.returncode != 0 and "protocol 'authors' sets ppo.ent_coef" in (
      proc.stderr)


def _apgt(seeds, alpha, config=None):
  venv, ppo = _agent(seeds, config, task='reacher3/g')
  return venv, agents.make('apgt', ppo.task, seeds, dict(
      AUTHORS, **(config or {})), sources=SOURCES, alpha=alpha)


def test_apgt_at_alpha_zero_is_ppo_on_the_segments_loop():
  venv, apgt = _apgt([0, 3], 0.0)
  log_apgt = loop.train(apgt, venv, 2, 6)
  venv, ppo = _agent([0, 3], task='reacher3/g')
  log_ppo = loop.train(ppo, venv, 2, 6)
  np.testing.assert_allclose(log_apgt.returns, log_ppo.returns, rtol=1e-6)
  for a, b in zip(apgt.parameters(), ppo.parameters(), strict=True):
    torch.testing.assert_close(a, b)
  # Each run's archive holds the states of the segments it updated on:
  # all its steps but those of its last segment (at most M = 32), after
  # which it was frozen.
  steps, counts = log_apgt.env_steps, apgt.archive.counts
  assert (counts <= np.minimum(steps, 1024)).all()
  assert (counts >= np.minimum(steps - 32, 1024)).all()


def test_apgt_batched_runs_equal_runs_alone_on_the_segments_loop():
  venv, together = _apgt([0, 5, 9], 0.5)
  log_together = loop.train(together, venv, 3, 6)
  venv, alone = _apgt([5], 0.5)
  log_alone = loop.train(alone, venv, 1, 6)
  np.testing.assert_allclose(log_together.returns[1], log_alone.returns[0],
                             rtol=1e-5)
  assert together._selected[1] == alone._selected[0]  # pylint: disable=protected-access
  np.testing.assert_allclose(together.archive.of(1), alone.archive.of(0),
                             rtol=1e-5, atol=1e-7)


def test_run_archive_keeps_each_runs_latest_k_states():
  archive = selection.RunArchive(2, 1, capacity=3)
  archive.add(1, np.array([[1.0], [2.0]]))
  archive.add(1, np.array([[3.0], [4.0]]))
  archive.add(0, np.array([[9.0]]))
  np.testing.assert_array_equal(archive.of(1)[:, 0], [2, 3, 4])
  np.testing.assert_array_equal(archive.of(0)[:, 0], [9])
  assert archive.counts.tolist() == [1, 3]


def _ptf(seeds, options, config=None):
  venv, ppo = _agent(seeds, config, task='reacher3/g')
  return venv, agents.make('ptf', ppo.task, seeds, dict(
      AUTHORS, **(config or {})), sources=SOURCES, options=options)


def test_ptf_with_c1_zero_learns_as_ppo_on_the_segments_loop():
  venv, ptf = _ptf([0, 3], {'c1': 0.0, 'learning_starts': 10})
  log_ptf = loop.train(ptf, venv, 2, 5)
  venv, ppo = _agent([0, 3], task='reacher3/g')
  log_ppo = loop.train(ppo, venv, 2, 5)
  np.testing.assert_allclose(log_ptf.returns, log_ppo.returns, rtol=1e-6)
  for a, b in zip(list(ptf.actor.parameters()) + list(ptf.critic.parameters()),
                  list(ppo.actor.parameters()) + list(ppo.critic.parameters()),
                  strict=True):
    torch.testing.assert_close(a, b)


def test_ptf_distils_on_the_segments_loop_and_runs_batched_as_alone():
  options = {'c1': 1.0, 'learning_starts': 10}
  venv, together = _ptf([0, 5, 9], options)
  log_together = loop.train(together, venv, 3, 5)
  venv, alone = _ptf([5], options)
  log_alone = loop.train(alone, venv, 1, 5)
  np.testing.assert_allclose(log_together.returns[1], log_alone.returns[0],
                             rtol=1e-5)
  for a, b in zip(together.actor.parameters(), alone.actor.parameters(),
                  strict=True):
    torch.testing.assert_close(a[1], b[0], rtol=1e-4, atol=1e-5)
  # The distillation pulled: the actor differs from PPO's with c1 = 0.
  venv, plain = _ptf([5], {'c1': 0.0, 'learning_starts': 10})
  loop.train(plain, venv, 1, 5)
  assert not torch.allclose(alone.actor.layers[0].weight,
                            plain.actor.layers[0].weight)


def test_a_run_of_the_authors_head_is_refused_as_a_source(tmp_path):
  venv, agent = _agent([0])
  path = str(tmp_path / 'authors.pt')
  agent.save(path, seed_indices=[0])
  with pytest.raises(ValueError, match="'tanh_softplus' policy head"):
    SourceModel('reacher2/g', path, agent.task.state_names,
                agent.task.action_names)

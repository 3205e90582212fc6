"""The baseline transfer methods: finetune, kickstart, source_policy, distill,
shaping.

Their math against hand-worked numbers (the weight surgery, the normaliser
carried over, the one-time selection's returns, the kickstart and
distillation losses), the surgery against the source models themselves on
reacher3 targets, the agent contract, and a launcher smoke run of all five
beside PPO.
"""

import dataclasses
import importlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

import agents
import baselines
import hetero_suite
from agents import loop
from agents import source_choice
from agents.distill import learning as distill_learning
from agents.evaluate import load_policy
from agents.finetune import normalizer as ft_normalizer
from agents.finetune import surgery
from agents.kickstart import learning as kick_learning
from agents.normalizer import RunningNormalizer
from agents.sources import SourceModel
from configs import base
from launch.sweep import methods
from tests.test_readme import markdown_modules

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SMALL = {'num_envs': 2, 'rollout_length': 16, 'update_epochs': 2,
         'num_minibatches': 2}
IDS = [f'reacher2/G{k}' for k in range(1, 5)]
BASELINES = ('finetune', 'kickstart', 'source_policy', 'distill', 'shaping')
LOG_SQRT_2PI = 0.5 * np.log(2 * np.pi)


def _info(task='reacher3/g'):
  domain, goal = task.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, [0], 1)
  return agents.TaskInfo(task, venv.state_spec.names, venv.action_spec.names)


def _sources(protocol='gae', task='reacher3/g'):
  info = _info(task)
  return [SourceModel(s, baselines.source_path(
      s, baselines.shipped_sources_dir(protocol)),
                      info.state_names, info.action_names) for s in IDS]


def _setup(method, seeds, task='reacher3/g', config=None, **kwargs):
  domain, goal = task.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, seeds,
                                          SMALL['num_envs'])
  info = agents.TaskInfo(task, venv.state_spec.names, venv.action_spec.names)
  return venv, agents.make(method, info, seeds, config or SMALL, **kwargs)


def _target_states(rng, n, extra_zero=True):
  """reacher3 states [1, n, 11]; joint 2's cos and sin 0 if `extra_zero`."""
  obs = rng.normal(scale=0.5, size=(1, n, 11))
  if extra_zero:
    obs[..., [2, 5]] = 0.0  # joint_cos/2, joint_sin/2: no reacher2 dim.
  return obs


# -- the surgery's math, by hand ---------------------------------------------


def test_input_weights_by_hand():
  # Source input j -> target input state_index[j]: rows 2, 0, 3; the third
  # is dropped (a 'mean'-rule constant dim), target row 1 has no source.
  w = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
  out = surgery.input_weights(w, [2, 0, 3], 4, keep=[True, True, False])
  np.testing.assert_array_equal(out, [[3, 4], [0, 0], [1, 2], [0, 0]])
  np.testing.assert_array_equal(surgery.input_weights(w, [2, 0, 3], 4)[3],
                                [5, 6])


def test_output_weights_and_log_std_by_hand():
  # Source action k -> target action action_index[k] = 2, 0; target
  # action 1 is extra: zero weights and bias (mean 0), the initial log std.
  w = np.array([[1.0, 2.0], [3.0, 4.0]])
  b = np.array([[0.5, -0.5]])
  w_t, b_t = surgery.output_weights(w, b, [2, 0], 3)
  np.testing.assert_array_equal(w_t, [[2, 0, 1], [4, 0, 3]])
  np.testing.assert_array_equal(b_t, [[-0.5, 0, 0.5]])
  np.testing.assert_array_equal(
      surgery.log_std(np.array([[-0.7, -0.4]]), [2, 0], 3, 0.25),
      [[-0.4, 0.25, -0.7]])


def test_normalizer_stats_by_hand():
  # Source dims 0, 1, 2 -> target dims 2, 0, 1; source dim 2 is constant.
  args = dict(source_mean=[1.0, 2.0, 3.0], source_var=[4.0, 5.0, 1e-9],
              source_count=5e4, state_index=[2, 0, 1], target_dim=4,
              constant_dims=[False, False, True])
  mean, var, count, fixed = surgery.normalizer_stats(constant_inputs='clip',
                                                     **args)
  np.testing.assert_array_equal(mean, [2, 3, 1, 0])  # Dim 3: the prior.
  np.testing.assert_array_equal(var, [5, 1e-9, 4, 1])
  np.testing.assert_array_equal(fixed, [True, True, True, False])
  # The source's count: once released, the carried statistics move as
  # slowly as in the source's own training.
  assert count == 5e4
  # 'mean': the constant dim is not seen at all: the prior, as unmapped.
  mean, var, _, fixed = surgery.normalizer_stats(constant_inputs='mean',
                                                 **args)
  np.testing.assert_array_equal(mean, [2, 0, 1, 0])
  np.testing.assert_array_equal(var, [5, 1, 4, 1])
  np.testing.assert_array_equal(fixed, [True, False, True, False])
  # 'centre': its mean, and a unit scale: sqrt(var + eps) = 1.
  mean, var, _, fixed = surgery.normalizer_stats(constant_inputs='centre',
                                                 **args)
  np.testing.assert_array_equal(mean, [2, 3, 1, 0])
  np.testing.assert_allclose(np.sqrt(var + 1e-8), [np.sqrt(5 + 1e-8), 1,
                                                   np.sqrt(4 + 1e-8),
                                                   np.sqrt(1 + 1e-8)])
  np.testing.assert_array_equal(fixed, [True, True, True, False])
  with pytest.raises(ValueError, match="clip, mean, centre, got 'nope'"):
    surgery.normalizer_stats(constant_inputs='nope', **args)
  np.testing.assert_array_equal(
      surgery.kept_inputs([False, True], 'mean'), [True, False])
  np.testing.assert_array_equal(
      surgery.kept_inputs([False, True], 'mean', norm_obs=False),
      [True, True])


def test_carried_normalizer_holds_its_fixed_dims_only():
  rng = np.random.default_rng(0)
  plain, held = RunningNormalizer(2, 3), ft_normalizer.CarriedNormalizer(2, 3)
  held.mean[:] = plain.mean[:] = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
  held.var[:] = plain.var[:] = [[1e-9, 2.0, 3.0], [4.0, 5.0, 6.0]]
  held.fixed[0, :2] = True  # Run 0 holds dims 0 and 1; run 1 holds none.
  for _ in range(3):
    x = rng.normal(size=(2, 5, 3))
    plain.update(x, mask=np.array([True, True]))
    held.update(x, mask=np.array([True, True]))
  np.testing.assert_array_equal(held.mean[0, :2], [1.0, 2.0])
  np.testing.assert_array_equal(held.var[0, :2], [1e-9, 2.0])
  # Elsewhere RunningNormalizer's arithmetic, bit for bit.
  np.testing.assert_array_equal(held.mean[0, 2], plain.mean[0, 2])
  np.testing.assert_array_equal(held.mean[1], plain.mean[1])
  np.testing.assert_array_equal(held.var[1], plain.var[1])
  np.testing.assert_array_equal(held.count, plain.count)
  # The mask is checkpointed; a state without it holds nothing.
  again = ft_normalizer.CarriedNormalizer(2, 3)
  again.load_state_dict(held.state_dict())
  np.testing.assert_array_equal(again.fixed, held.fixed)
  again.load_state_dict(plain.state_dict())
  assert not again.fixed.any()
  converted = ft_normalizer.carried(plain)
  np.testing.assert_array_equal(converted.mean, plain.mean)
  assert not converted.fixed.any()
  assert ft_normalizer.carried(held) is held


# -- the one-time selection and the sources' actions ---------------------------


def test_rollout_returns_by_hand():
  # gamma 0.5: G_2 = 3; step 1 ends its episode (a truncation: nothing is
  # bootstrapped before the target has a critic): G_1 = 2; G_0 = 1 + .5 * 2.
  returns = source_choice.rollout_returns(
      np.array([1.0, 2.0, 3.0]), np.array([False, False, False]),
      np.array([False, True, False]), 0.5)
  np.testing.assert_allclose(returns, [2.0, 2.0, 3.0])
  returns = source_choice.rollout_returns(
      np.array([1.0, 2.0, 3.0]), np.array([False, False, False]),
      np.array([False, False, False]), 0.5)
  np.testing.assert_allclose(returns, [1 + 0.5 * (2 + 0.5 * 3), 2 + 1.5, 3])


class _FakeSource:

  def __init__(self, source_id, fn):
    self.source_id, self._fn = source_id, fn

  def value(self, states):
    return self._fn(states[..., 0])


def test_select_is_eq_10_and_source_index():
  # Two runs, K = 5 states; the target's V-sequence is x; source 1 is an
  # affine map of it (distance 0), source 0 its reverse.
  states = np.arange(10.0).reshape(2, 5, 1)
  fakes = [_FakeSource('a', lambda x: -x), _FakeSource('b',
                                                       lambda x: 3 * x - 7)]
  selected, distances = source_choice.select(fakes, states, states[..., 0])
  np.testing.assert_array_equal(selected, [1, 1])
  np.testing.assert_allclose(distances[1], 0.0, atol=1e-12)
  assert source_choice.source_index(fakes, '') is None
  assert source_choice.source_index(fakes, 'b') == 1
  with pytest.raises(ValueError, match=r"sources a, b .*got 'c'"):
    source_choice.source_index(fakes, 'c')
  # [T, R, B, ...] -> [R, T * B, ...].
  x = np.arange(12).reshape(3, 2, 2)
  np.testing.assert_array_equal(source_choice.per_run(x),
                                [[0, 1, 4, 5, 8, 9], [2, 3, 6, 7, 10, 11]])


def test_source_actions_in_target_dims():
  sources = _sources()
  obs = _target_states(np.random.default_rng(0), 6, extra_zero=False)
  raw = np.stack([obs[0, :3], obs[0, 3:]])[:, None]  # [T=2, R=1, B=3, 11]
  raw = np.concatenate([raw, raw[:, :, ::-1]], axis=1)  # R = 2.
  mean, std, mask = source_choice.source_actions(sources, [3, 0], raw, 3)
  for r, n in enumerate((3, 0)):
    src_mean, src_std = sources[n].policy(raw[:, r])
    np.testing.assert_allclose(mean[:, r, :, :2],
                               np.clip(src_mean, -1, 1))
    np.testing.assert_allclose(std[:, r, :, :2],
                               np.broadcast_to(src_std, src_mean.shape))
  np.testing.assert_array_equal(mean[..., 2], 0.0)
  np.testing.assert_array_equal(std[..., 2], 1.0)
  np.testing.assert_array_equal(mask, np.broadcast_to([1, 1, 0], mask.shape))


# -- finetune ----------------------------------------------------------------


def _goal_dims(source):
  """The target dims of the source dims it never saw vary (a fixed goal's),
  and those dims in the source's layout."""
  const = np.flatnonzero(source.constant_dims)
  return source.state_index[const], const


def _source_inputs(source, obs):
  """The normalised inputs of `source`'s network on target states, as
  `SourceModel` builds them for its rule (its private `_inputs`)."""
  z, lead = source._inputs(obs)  # pylint: disable=protected-access
  return z.numpy().reshape(lead + (-1,))


@pytest.mark.parametrize('protocol', ['gae', 'paper'])
@pytest.mark.parametrize('rule', ['mean', 'clip', 'centre'])
def test_finetune_acts_as_the_source_until_it_learns(protocol, rule):
  # A reacher3 target from each reacher2 source of each shipped set (trained
  # under gae in baselines/sources/, under the paper protocol in
  # baselines/sources/paper/), through act(), which folds every state into
  # the running normaliser: on states at the source's own goal, at g' and
  # at random goals, the mean, std and value stay the source's, and so does
  # what its network reads on the goal dims.
  sources = _sources(protocol)
  info = _info()
  rng = np.random.default_rng(1)
  # A state whose extra dims are 0, and (the extra dims' rows are 0) any
  # state, at the source's own goal, at g' and at random goals.
  states = [_target_states(rng, 64), _target_states(rng, 64, False)]
  for goal in ('g', 'g_prime'):
    venv = hetero_suite.VectorEnv.for_seeds('reacher3', goal, [0], 8)
    states.append(venv.reset()[None])
  for n, source_id in enumerate(IDS):
    agent = agents.make('finetune', info, [0, 1], SMALL, sources=sources,
                        options={'source': source_id,
                                 'source_constants': rule})
    source = sources[n].with_constant_inputs(rule)
    # The source as its own PPO sees its own layout of the state (its
    # normaliser as trained: the 'clip' rule).
    own, _ = load_policy(sources[n].path)
    goal_t, goal_s = _goal_dims(source)
    assert len(goal_t) == 3  # goal/x, goal/y, to_goal/z.
    for obs in states * 2:  # Each batch twice: the normaliser folds it in.
      obs2 = np.concatenate([obs, obs])  # Both runs.
      agent.act(obs2)
      mean, log_std = agent.policy(obs2)
      src_mean, src_std = source.policy(obs[0])
      z = agent.obs_norm.normalize(obs2)
      for r in range(2):
        np.testing.assert_allclose(mean[r, :, :2].numpy(), src_mean,
                                   rtol=1e-5, atol=1e-6)
        np.testing.assert_array_equal(mean[r, :, 2].numpy(), 0.0)
        np.testing.assert_allclose(agent.value(obs2)[r],
                                   source.value(obs[0]), rtol=1e-5,
                                   atol=1e-5)
        if rule != 'mean':  # Under 'mean' the goal rows are 0.
          np.testing.assert_allclose(
              z[r][..., goal_t], _source_inputs(source, obs[0])[..., goal_s],
              rtol=1e-6, atol=1e-6)
      if rule == 'clip':
        own_mean, _ = own.policy(obs[..., source.state_index])
        np.testing.assert_allclose(mean[0, :, :2].numpy(),
                                   own_mean[0].numpy(), rtol=1e-5,
                                   atol=1e-6)
        np.testing.assert_allclose(
            agent.value(obs2)[0], own.value(obs[..., source.state_index])[0],
            rtol=1e-5, atol=1e-5)
      np.testing.assert_allclose(torch.exp(log_std[:, 0, :2]).numpy(),
                                 np.stack([src_std] * 2), rtol=1e-6)
      np.testing.assert_array_equal(log_std[:, 0, 2].numpy(), 0.0)
    # The normaliser: the source's statistics held on the mapped dims (no
    # gradient step yet), the others running from the prior, at the
    # source's count plus these batches.
    mapped = [0, 1, 3, 4]
    np.testing.assert_array_equal(agent.obs_norm.mean[0, mapped],
                                  source.obs_norm.mean[0, :4])
    np.testing.assert_array_equal(agent.obs_norm.var[0, mapped],
                                  source.obs_norm.var[0, :4])
    np.testing.assert_array_equal(agent.obs_norm.fixed[:, [2, 5]], False)
    np.testing.assert_array_equal(agent.obs_norm.fixed[:, mapped], True)
    np.testing.assert_allclose(agent.obs_norm.count,
                               source.obs_norm.count[0]
                               + sum(len(o[0]) for o in states) * 2)


def test_finetune_first_rollouts_on_g_prime_are_the_source_policy():
  # The drift this guards against: the target's normaliser running on from
  # the source's statistics moved the near-zero variance of G1's goal
  # dims, and with it the goal's input (-10 at the clip, then toward 0),
  # on g' where the target's goal is not the source's: the mean left the
  # source's by 0.67 within these 160 steps. Here, ten rollouts of act()
  # in a real VectorEnv, no update: the mean stays the source's, on the
  # states acted on.
  config = dict(SMALL, num_envs=8)
  seeds = [0, 1]
  venv = hetero_suite.VectorEnv.for_seeds('reacher3', 'g_prime', seeds, 8)
  sources = _sources('gae', 'reacher3/g_prime')
  info = _info('reacher3/g_prime')
  agent = agents.make('finetune', info, seeds, config, sources=sources,
                      options={'source': 'reacher2/G1'})
  source = sources[0]
  goal_t, goal_s = _goal_dims(source)
  shape = (len(seeds), 8)
  obs = venv.reset().reshape(shape + (-1,))
  worst = 0.0
  for _ in range(10 * config['rollout_length']):
    actions = agent.act(obs)
    mean, _ = agent.policy(obs)  # After act() folded `obs` in.
    src_mean, _ = source.policy(obs)
    worst = max(worst, np.abs(mean[..., :2].numpy() - src_mean).max())
    np.testing.assert_array_equal(mean[..., 2].numpy(), 0.0)
    # The goal dims' path: what the network reads there is the source's.
    np.testing.assert_allclose(
        agent.obs_norm.normalize(obs)[..., goal_t],
        _source_inputs(source, obs)[..., goal_s], atol=1e-6)
    obs = venv.step(actions.reshape(venv.num_envs, -1))[0].reshape(
        shape + (-1,))
  assert worst <= 1e-3, worst
  # The goal is not G1's: the source's network reads it at the clip.
  np.testing.assert_array_equal(
      np.abs(_source_inputs(source, obs)[..., goal_s[:2]]), 10.0)
  assert agent.num_updates.sum() == 0


def test_finetune_learns_after_the_surgery():
  # One update after the surgery on g': the transplanted weights and the
  # unmapped dims' rows (zero at the surgery) move, and so does the policy;
  # the carried statistics are the source's until then, and run from then
  # on (held for good, the goal's input would stay at the clip).
  venv, agent = _setup('finetune', [0, 1], task='reacher3/g_prime',
                       sources=_sources('gae', 'reacher3/g_prime'),
                       options={'source': 'reacher2/G1'})
  source = agent.sources[0]
  actor0 = agent.actor.layers[0].weight.detach().clone()
  critic0 = agent.critic.layers[0].weight.detach().clone()
  np.testing.assert_array_equal(actor0[:, [2, 5]].numpy(), 0.0)
  seen = []
  loop.train(agent, venv, 2, episodes=20, max_env_steps=16,
             on_update=lambda m, d: seen.append(m))
  assert len(seen) == 1 and 'losses/policy' in seen[0]
  actor1 = agent.actor.layers[0].weight.detach()
  critic1 = agent.critic.layers[0].weight.detach()
  for before, after in ((actor0, actor1), (critic0, critic1)):
    for r in range(2):
      assert (after[r, [2, 5]] != 0).any()  # The unmapped rows learn.
      mapped = [0, 1, 3, 4, 6, 7, 8, 9, 10]
      assert not torch.equal(after[r, mapped], before[r, mapped])
  obs = _target_states(np.random.default_rng(4), 32, False)
  mean, _ = agent.policy(np.concatenate([obs, obs]))
  src_mean, _ = source.policy(obs[0])
  assert np.abs(mean[:, :, :2].numpy() - src_mean).max() > 1e-3
  np.testing.assert_array_equal(agent.obs_norm.mean[:, 0],
                                source.obs_norm.mean[0, 0])
  np.testing.assert_array_equal(agent.obs_norm.var[:, 6],
                                source.obs_norm.var[0, 4])  # goal/x.
  assert (agent.obs_norm.mean[:, [2, 5]] != 0).all()
  np.testing.assert_allclose(agent.obs_norm.count,
                             source.obs_norm.count[0] + 16 * 2)
  # Released at the first gradient step: the next states move the goal's
  # statistics, and its input walks in from the clip.
  assert not agent.obs_norm.fixed.any()
  goal_t, goal_s = _goal_dims(source)
  states = np.concatenate([obs, obs])
  before = np.abs(agent.obs_norm.normalize(states)[..., goal_t[:2]])
  np.testing.assert_array_equal(before, 10.0)  # Not G1's goal: the clip.
  for _ in range(64):
    agent.act(states[:, :2])
  assert (agent.obs_norm.var[:, goal_t[0]]
          > 100 * source.obs_norm.var[0, goal_s[0]]).all()
  after = np.abs(agent.obs_norm.normalize(states)[..., goal_t[:2]])
  assert after.mean() < before.mean()


def test_finetune_selects_on_the_first_rollout_then_learns():
  venv, agent = _setup('finetune', [0, 1], sources=_sources())
  seen = []
  loop.train(agent, venv, 2, episodes=20, max_env_steps=16,
             on_update=lambda m, d: seen.append(m))
  # The first update: the selection, then the surgery.
  (first,) = seen
  assert first['selection/source'].shape == (2,) and agent.chosen
  assert sorted(k for k in first if k.startswith('selection/distance/')) == [
      f'selection/distance/{s}' for s in IDS]
  np.testing.assert_array_equal(first['selection/source'], agent.selected)
  assert not agent.optimizer.state  # Adam starts afresh on the source.
  obs = _target_states(np.random.default_rng(2), 32, extra_zero=False)
  obs2 = np.concatenate([obs, obs])
  mean, _ = agent.policy(obs2)
  for r, n in enumerate(agent.selected):
    src_mean, _ = agent.sources[n].policy(obs[0])
    np.testing.assert_allclose(mean[r, :, :2].numpy(), src_mean, rtol=1e-5,
                               atol=1e-6)
    np.testing.assert_allclose(agent.value(obs2)[r],
                               agent.sources[n].value(obs[0]), rtol=1e-5,
                               atol=1e-5)
  before = [p.detach().clone() for p in agent.parameters()]
  selected = agent.selected.copy()
  # Then plain PPO: it learns, and keeps its source.
  seen.clear()
  loop.train(agent, venv, 2, episodes=20, max_env_steps=16,
             on_update=lambda m, d: seen.append(m))
  np.testing.assert_array_equal(seen[0]['selection/source'], selected)
  assert 'losses/policy' in seen[0]
  assert any(not torch.equal(a, b) for a, b in zip(before, agent.parameters(),
                                                   strict=True))


def test_finetune_checkpoint_restores_into_ppo(tmp_path):
  venv, agent = _setup('finetune', [0, 1], sources=_sources(),
                       options={'source': 'reacher2/G1'})
  loop.train(agent, venv, 2, episodes=2, max_env_steps=32)
  path = str(tmp_path / 'ft.pt')
  agent.save(path)
  _, again = _setup('finetune', [0, 1], sources=_sources())
  again.restore(path)
  np.testing.assert_array_equal(again.selected, [0, 0])
  for key in ('mean', 'var', 'count', 'fixed'):
    np.testing.assert_array_equal(getattr(again.obs_norm, key),
                                  getattr(agent.obs_norm, key))
  policy, _ = load_policy(path)
  obs = _target_states(np.random.default_rng(3), 4, False).repeat(2, 0)
  np.testing.assert_array_equal(policy.act(obs, deterministic=True),
                                agent.act(obs, deterministic=True))


def test_finetune_refuses_what_surgery_cannot_do():
  sources = _sources()
  with pytest.raises(ValueError, match=r"reacher2/G1, .*reacher2/G4 .*got "
                     r"'reacher2/G9'"):
    _setup('finetune', [0], sources=sources,
           options={'source': 'reacher2/G9'})
  with pytest.raises(ValueError, match='hidden=64, the target PPO hidden=32'):
    _setup('finetune', [0], config=dict(SMALL, hidden=32), sources=sources)
  with pytest.raises(ValueError, match='num_layers=3, the target PPO '
                     'num_layers=4'):
    _setup('finetune', [0], config=dict(SMALL, num_layers=4),
           sources=sources)
  with pytest.raises(ValueError, match="policy_head 'gaussian'"):
    _setup('finetune', [0], config=dict(SMALL, policy_head='tanh_softplus'),
           sources=sources)
  with pytest.raises(ValueError, match='norm_obs=True, the target PPO '
                     'norm_obs=False'):
    _setup('finetune', [0], config=dict(SMALL, norm_obs=False),
           sources=sources)
  with pytest.raises(ValueError, match='source_constants must be one of'):
    _setup('finetune', [0], sources=sources,
           options={'source_constants': 'zero'})
  with pytest.raises(ValueError, match='needs at least one source'):
    _setup('finetune', [0])
  # Two source dims on one target input: no surgery can carry both.
  source = sources[0].with_constant_inputs('mean')
  source.state_index = source.state_index.copy()
  source.state_index[1] = source.state_index[0]
  with pytest.raises(ValueError, match='several of its dims to one'):
    surgery.check_compatible(source, agents.PPOConfig())


# -- source_policy -------------------------------------------------------------


def test_source_policy_acts_with_the_clipped_source_mean():
  info = _info('reacher3/g_prime')
  sources = _sources('paper', 'reacher3/g_prime')
  agent = agents.make('source_policy', info, [0], SMALL, sources=sources,
                      options={'source': 'reacher2/G2'})
  # Large states drive some means past [-1, 1]: the clip must show.
  obs = _target_states(np.random.default_rng(4), 256, False) * 4
  actions = agent.act(obs)
  src_mean, _ = sources[1].policy(obs[0])
  assert (np.abs(src_mean) > 1).any()
  np.testing.assert_allclose(actions[0, :, :2], np.clip(src_mean, -1, 1),
                             rtol=1e-5, atol=1e-6)
  np.testing.assert_array_equal(actions[0, :, 2], 0.0)
  np.testing.assert_array_equal(agent.act(obs, deterministic=True), actions)


def test_source_policy_selects_once_and_learns_nothing(tmp_path):
  venv, agent = _setup('source_policy', [0, 1], sources=_sources())
  seen = []
  loop.train(agent, venv, 2, episodes=20, max_env_steps=16,
             on_update=lambda m, d: seen.append(m))
  assert agent.chosen and len(seen) == 1
  assert set(seen[0]['selection/source']) <= {0, 1, 2, 3}
  frozen = [p.detach().clone() for p in agent.parameters()]
  norm = agent.obs_norm.state_dict()
  seen.clear()
  log = loop.train(agent, venv, 2, episodes=1)
  assert log.success.shape == (2, 1)
  # Nothing learned: the parameters and the normaliser are as transplanted.
  for a, b in zip(frozen, agent.parameters(), strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)
  for k, v in agent.obs_norm.state_dict().items():
    np.testing.assert_array_equal(v, norm[k])
  seen.clear()
  loop.train(agent, venv, 2, episodes=1, max_env_steps=32,
             on_update=lambda m, d: seen.append(m))
  assert [sorted(m) for m in seen] == [['selection/source']] * 2
  obs = _target_states(np.random.default_rng(5), 8, False).repeat(2, 0)
  for r, n in enumerate(agent.selected):
    src_mean, _ = agent.sources[n].policy(obs[r])
    np.testing.assert_allclose(agent.act(obs)[r, :, :2],
                               np.clip(src_mean, -1, 1), rtol=1e-5,
                               atol=1e-6)
  # The contract: freeze, save, restore, and a checkpoint that restores
  # into a PPO acting the same.
  agent.freeze(np.array([True, False]))
  path = str(tmp_path / 'sp.pt')
  agent.save(path)
  _, again = _setup('source_policy', [0, 1], sources=_sources())
  again.restore(path)
  assert again.chosen
  np.testing.assert_array_equal(again.act(obs), agent.act(obs))
  policy, _ = load_policy(path)
  np.testing.assert_array_equal(policy.act(obs, deterministic=True),
                                agent.act(obs))


# -- kickstart -----------------------------------------------------------------


def test_kickstart_loss_by_hand():
  np.testing.assert_allclose(
      kick_learning.kickstart_weight(0.1, 10, np.array([0, 5, 10, 20])),
      [0.1, 0.05, 0.0, 0.0])
  # Sample 1: (0.5 - 1)^2 + 0 = 0.25; sample 2: 1 + 1 = 2 (dim 2 masked).
  # Mean 1.125, times 0.5.
  mean = torch.tensor([[[0.5, 0.0, 1.0], [0.0, 0.0, 0.0]]])
  target = torch.tensor([[[1.0, 0.0, 0.0], [1.0, -1.0, 0.5]]])
  mask = torch.tensor([[[1.0, 1.0, 0.0], [1.0, 1.0, 0.0]]])
  loss = kick_learning.kickstart_loss(mean, target, mask, np.array([0.5]))
  np.testing.assert_allclose(loss.numpy(), [0.5625], rtol=1e-6)


def test_kickstart_is_the_docs_example(tmp_path, monkeypatch):
  (tmp_path / 'kickstart.py').write_text(markdown_modules()['kickstart.py'])
  monkeypatch.syspath_prepend(str(tmp_path))
  sys.modules.pop('kickstart', None)
  example = importlib.import_module('kickstart')
  try:
    # The example's options, and `source_constants` at the models' rule.
    registered = dataclasses.asdict(agents.KickstartOptions())
    assert registered.pop('source_constants') == 'clip'
    assert registered == dataclasses.asdict(example.KickstartOptions())
    options = {'beta': 2.0, 'decay_updates': 3}
    runs = []
    for name in ('kickstart', 'kickstart:Kickstart'):
      venv, agent = _setup(name, [3, 4], sources=_sources(), options=options)
      # Past update 0 (where the registered one selects on the returns)
      # both select against the critic: the same numbers.
      agent.num_updates[:] = 1
      log = loop.train(agent, venv, 2, episodes=2, max_env_steps=64)
      runs.append((agent, log))
    (mine, log_mine), (theirs, log_theirs) = runs
    np.testing.assert_array_equal(log_mine.returns, log_theirs.returns)
    np.testing.assert_array_equal(mine.selected, theirs.selected)
    for a, b in zip(mine.parameters(), theirs.parameters(), strict=True):
      torch.testing.assert_close(a, b, rtol=0, atol=0)
    _, ppo = _setup('ppo', [3, 4])
    venv, _ = _setup('ppo', [3, 4])
    loop.train(ppo, venv, 2, episodes=2, max_env_steps=64)
    assert not torch.equal(ppo.actor.layers[-1].weight,
                           mine.actor.layers[-1].weight)
  finally:
    sys.modules.pop('kickstart', None)
  with pytest.raises(ValueError, match='decay_updates must be an integer'):
    agents.KickstartOptions(decay_updates=0)
  with pytest.raises(ValueError, match='beta must be >= 0'):
    agents.KickstartOptions(beta=-1.0)


def test_kickstart_selects_on_the_returns_at_update_0_then_the_critic(
    monkeypatch):
  venv, agent = _setup('kickstart', [0, 1], sources=_sources())
  calls = []
  select = source_choice.select

  def spy(sources, states, target_values):
    calls.append((states.copy(), np.array(target_values),
                  agent.value(states)))
    return select(sources, states, target_values)

  monkeypatch.setattr(source_choice, 'select', spy)
  returns = []  # Each update's rollout returns (its arrays are reused).
  extras = agent.batch_extras

  def extras_spy(rollout):
    returns.append(source_choice.per_run(source_choice.rollout_returns(
        rollout.rewards, rollout.terminated, rollout.truncated,
        agent.config.gamma)))
    return extras(rollout)

  monkeypatch.setattr(agent, 'batch_extras', extras_spy)
  loop.train(agent, venv, 2, episodes=20, max_env_steps=48)
  assert len(calls) == 3
  (_, first, critic) = calls[0]
  np.testing.assert_array_equal(first, returns[0])
  assert not np.allclose(first, critic)
  for _, values, critic in calls[1:]:
    np.testing.assert_array_equal(values, critic)
  # A run at its update 0 beside one past it: each by its own rule.
  agent.num_updates[:] = [0, 5]
  rollout = agent.rollout()  # The last one, still in the buffers.
  calls.clear()
  extras_spy(rollout)
  states = source_choice.per_run(rollout.raw_obs)
  np.testing.assert_array_equal(calls[0][1][0], returns[-1][0])
  np.testing.assert_array_equal(calls[0][1][1], agent.value(states)[1])


def test_kickstart_source_constants(monkeypatch):
  with pytest.raises(ValueError, match="source_constants must be one of "
                     "clip, mean, centre, got 'zero'"):
    agents.KickstartOptions(source_constants='zero')
  with pytest.raises(ValueError, match='source_constants must be one of'):
    _setup('kickstart', [0], sources=_sources(),
           options={'source_constants': 'zero'})
  # The option reaches load_sources, and the models see by it.
  seen = []
  load = agents.sources.load_sources

  def spy(sources, task, constant_inputs=None, agent=None):
    seen.append(constant_inputs)
    return load(sources, task, constant_inputs, agent)

  monkeypatch.setattr(agents.sources, 'load_sources', spy)
  for rule in ('centre', 'mean', 'clip'):
    _, agent = _setup('kickstart', [0], sources=_sources(),
                      options={'source_constants': rule})
    assert seen[-1] == rule
    assert {s.constant_inputs for s in agent.sources} == {rule}
  _, agent = _setup('kickstart', [0], sources=_sources())
  assert seen[-1] == 'clip'


def test_kickstart_section_resumes_an_older_workdir():
  # A workdir written before kickstart had `source_constants` resumes: it
  # ran at the models' own rule, the default.
  from launch.scoring import settings  # pylint: disable=import-outside-toplevel
  from launch.sweep import workdir as workdir_lib  # pylint: disable=import-outside-toplevel
  new = workdir_lib.plain(base.get_config())
  old = json.loads(json.dumps(new))
  del old['kickstart']['source_constants']
  result = settings.result_config
  assert result(old) == result(new)
  new['kickstart']['source_constants'] = 'mean'
  assert result(old) != result(new)


# -- distill -------------------------------------------------------------------


def test_distillation_loss_by_hand():
  # Dim 0: p = N(1, 0.5^2), q = N(0, 1): 0 + (0.25 + 1) / 2 + log sqrt(2pi).
  # Dim 1: p = N(0.5, 1), q = N(0.5, 2^2): log 2 + 1 / 8 + log sqrt(2pi).
  # Dim 2: masked (the source does not drive it).
  ce = (0.625 + LOG_SQRT_2PI) + (np.log(2) + 0.125 + LOG_SQRT_2PI)
  loss = distill_learning.distillation_loss(
      src_mean=torch.tensor([[[1.0, 0.5, 9.0]]]),
      src_std=torch.tensor([[[0.5, 1.0, 1.0]]]),
      mask=torch.tensor([[[1.0, 1.0, 0.0]]]),
      mean=torch.tensor([[[0.0, 0.5, -3.0]]]),
      log_std=torch.tensor([[[0.0, np.log(2.0), 0.0]]]), weight=0.1)
  np.testing.assert_allclose(loss.numpy(), [0.1 * ce], rtol=1e-6)


def test_distill_weight_is_fixed_and_selection_logged():
  venv, agent = _setup('distill', [0, 1], sources=_sources(),
                       options={'weight': 0.5})
  seen = []
  loop.train(agent, venv, 2, episodes=2, max_env_steps=48,
             on_update=lambda m, d: seen.append(m))
  assert len(seen) == 3
  for m in seen:
    assert m['selection/source'].shape == (2,)
    assert (m['losses/extra'] > 0).all()
  mb = {'src_mean': torch.zeros(2, 4, 3), 'src_std': torch.ones(2, 4, 3),
        'src_mask': torch.ones(2, 4, 3), 'mean': torch.ones(2, 4, 3),
        'log_std': agent.log_std.detach()}
  early = agent.extra_actor_loss(mb)
  agent.num_updates[:] = 10_000  # No decay, unlike kickstart's.
  torch.testing.assert_close(agent.extra_actor_loss(mb), early)
  # A fixed source.
  _, fixed = _setup('distill', [0, 1], sources=_sources(),
                    options={'source': 'reacher2/G3'})
  np.testing.assert_array_equal(fixed.selected, [2, 2])
  with pytest.raises(ValueError, match='weight must be >= 0'):
    agents.DistillOptions(weight=-0.1)
  # Weight 0 is PPO.
  venv, zero = _setup('distill', [3], sources=_sources(),
                      options={'weight': 0.0})
  loop.train(zero, venv, 1, episodes=2, max_env_steps=48)
  venv, ppo = _setup('ppo', [3])
  loop.train(ppo, venv, 1, episodes=2, max_env_steps=48)
  for a, b in zip(zero.parameters(), ppo.parameters(), strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)


# -- config and launcher -------------------------------------------------------


def test_config_sections_are_the_options_defaults():
  config = base.get_config()
  for name, cls in (('finetune', agents.FinetuneOptions),
                    ('kickstart', agents.KickstartOptions),
                    ('source_policy', agents.SourcePolicyOptions),
                    ('distill', agents.DistillOptions)):
    assert config[name].to_dict() == dataclasses.asdict(cls()), name
    method = methods.parse(name)
    assert (method.agent, method.options_key) == (name, name)
    assert method.uses_sources


def test_launcher_smoke_all_baselines(tmp_path):
  workdir = tmp_path / 'b20'
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
       '--config.methods=ppo,' + ','.join(BASELINES),
       '--config.num_seeds=2', '--config.episodes=6',
       '--config.ppo.rollout_length=16',
       '--config.ppo.update_epochs=1', '--config.ppo.num_envs=2',
       f'--workdir={workdir}'], capture_output=True, text=True, cwd=ROOT,
      check=False, env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-3000:]
  with open(workdir / 'report.json') as f:
    results = json.load(f)['results']
  assert {(r['target'], r['method']) for r in results} == {
      (t, m) for t in ('reacher3/g', 'reacher3/g_prime')
      for m in ('ppo',) + BASELINES}
  for r in results:
    if r['method'] == 'ppo':
      continue
    # Each run's source, as APGT's selection shares.
    assert sorted(r['selection']) == IDS, r['method']
    shares = np.array(list(r['selection'].values()))
    assert set(np.round(shares.sum(0), 2)) <= {0.0, 1.0} and shares.sum()
  text = (workdir / 'report.md').read_text()
  for name in BASELINES:
    assert name in text

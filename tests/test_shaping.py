"""Reward shaping from a source critic: the math by hand, the shaped return's
telescoping (Ng et al.'s invariance), and the agent on real rollouts."""

import dataclasses

import numpy as np
import pytest
import torch

import agents
from agents import loop
from agents.shaping import learning
from configs import base
from launch import methods
from tests.test_baselines_agents import SMALL
from tests.test_baselines_agents import _setup
from tests.test_baselines_agents import _sources


def test_next_potentials_by_hand():
  # One env, four steps: the episode goes on after step 0, truncates at
  # step 1 (s' is the final observation, phi 7), terminates at step 2
  # (phi(s') = 0), and step 3 is followed by the state after the rollout.
  phi = np.array([1.0, 2.0, 3.0, 4.0])
  nxt = learning.next_potentials(
      phi, phi_after=5.0, phi_final=np.array([0.0, 7.0, 8.0, 0.0]),
      terminated=np.array([False, False, True, False]),
      truncated=np.array([False, True, False, False]))
  np.testing.assert_array_equal(nxt, [2.0, 7.0, 0.0, 5.0])


def test_shaped_rewards_by_hand():
  # r + w (gamma phi' - phi): -1 + 0.5 (0.9 * 2 - 1) = -0.6.
  out = learning.shaped_rewards(np.array([-1.0, 1.0]), np.array([1.0, -4.0]),
                                np.array([2.0, 0.0]), gamma=0.9, weight=0.5)
  np.testing.assert_allclose(out, [-0.6, 1.0 + 0.5 * 4.0])


def test_a_terminated_episodes_shaped_return_is_its_return_minus_w_phi0():
  # Ng et al.: sum_t gamma^t (r_t + w (gamma phi_{t+1} - phi_t)) telescopes
  # to the return - w phi(s_0) when phi = 0 at the terminal state.
  rng = np.random.default_rng(3)
  gamma, weight, t = 0.97, 0.7, 25
  rewards, phi = rng.normal(size=t), rng.normal(size=t)
  terminated = np.zeros(t, bool)
  terminated[-1] = True
  nxt = learning.next_potentials(phi, rng.normal(), np.zeros(t), terminated,
                                 np.zeros(t, bool))
  shaped = learning.shaped_rewards(rewards, phi, nxt, gamma, weight)
  discount = gamma ** np.arange(t)
  np.testing.assert_allclose((discount * shaped).sum(),
                             (discount * rewards).sum() - weight * phi[0])


def test_options_and_config_section():
  config = base.get_config()
  assert config.shaping.to_dict() == dataclasses.asdict(
      agents.ShapingOptions())
  method = methods.parse('shaping')
  assert (method.agent, method.options_key) == ('shaping', 'shaping')
  assert method.uses_sources
  with pytest.raises(ValueError, match='weight must be >= 0'):
    agents.ShapingOptions(weight=-1.0)
  with pytest.raises(ValueError, match='source must be one of'):
    _setup('shaping', [0], sources=_sources(), options={'source': 'x/G9'})
  with pytest.raises(ValueError, match='needs at least one source'):
    _setup('shaping', [0])


def test_the_source_is_chosen_once_and_phi_is_its_critic():
  venv, agent = _setup('shaping', [0, 1], sources=_sources())
  np.testing.assert_array_equal(agent.selected, [-1, -1])
  seen = []
  loop.train(agent, venv, 2, episodes=2, max_env_steps=48,
             on_update=lambda m, d: seen.append(m['selection/source']))
  assert len(seen) == 3
  assert (seen[0] >= 0).all()
  for s in seen[1:]:
    np.testing.assert_array_equal(s, seen[0])  # Fixed once chosen.
  states = np.random.default_rng(0).normal(size=(3, 2, 4, 11))
  phi = agent.potential(states)
  for r in range(2):
    source = agent.sources[agent.selected[r]]
    np.testing.assert_allclose(phi[:, r], source.value(states[:, r]))
  # A fixed source.
  _, fixed = _setup('shaping', [0, 1], sources=_sources(),
                    options={'source': 'reacher2/G3'})
  np.testing.assert_array_equal(fixed.selected, [2, 2])


def test_the_critic_learns_the_shaped_rewards():
  _, agent = _setup('shaping', [0], sources=_sources(),
                    config=dict(SMALL, gae_lambda=0.0),
                    options={'source': 'reacher2/G1'})
  rng = np.random.default_rng(1)
  steps, envs = SMALL['rollout_length'], SMALL['num_envs']
  obs = rng.normal(size=(steps, 1, envs, 11))
  rollout = agents.ppo.agent.Rollout(
      raw_obs=obs, obs=obs, actions=np.zeros((steps, 1, envs, 3)),
      log_prob=np.zeros((steps, 1, envs)), values=np.zeros((steps, 1, envs)),
      next_values=np.zeros((steps, 1, envs)),
      rewards=rng.normal(size=(steps, 1, envs)),
      terminated=np.zeros((steps, 1, envs), bool),
      truncated=np.zeros((steps, 1, envs), bool),
      raw_final_obs=np.full(obs.shape, np.nan),
      raw_next_obs=rng.normal(size=(1, envs, 11)))
  # With zero values and lambda 0 (the paper protocol), each step's return
  # target is its (shaped) reward.
  _, returns = agent.advantages(rollout)
  phi = agent.sources[0].value(obs)
  phi_next = np.concatenate([phi[1:], agent.sources[0].value(
      rollout.raw_next_obs)[None]])
  np.testing.assert_allclose(
      returns, rollout.rewards + agent.config.gamma * phi_next - phi,
      rtol=1e-6)


def test_weight_zero_is_ppo():
  venv, zero = _setup('shaping', [3], sources=_sources(),
                      options={'weight': 0.0})
  loop.train(zero, venv, 1, episodes=2, max_env_steps=48)
  venv, ppo = _setup('ppo', [3])
  loop.train(ppo, venv, 1, episodes=2, max_env_steps=48)
  for a, b in zip(zero.parameters(), ppo.parameters(), strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)

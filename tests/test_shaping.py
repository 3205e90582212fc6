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
from launch.sweep import methods
from tests.test_baselines_agents import SMALL
from tests.test_baselines_agents import _info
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


class _FirstDim:
  """A stand-in source critic whose value is the state's first dim: phi of
  every state the agent reads is then a number picked by hand."""

  def value(self, raw_obs):
    return np.asarray(raw_obs)[..., 0]


@pytest.mark.parametrize('bootstrap', [True, False])
def test_phi_at_episode_ends_through_the_agent(bootstrap):
  # One run, one env, four steps through act and observe, as the loop
  # drives them: s0 -> s1; s1 truncated (final observation f), the next
  # episode starting at s2; s2 terminated (final g), the next at s3; s3 ->
  # s4 past the rollout's end. With phi(s) = s[0]: phi(s0..s4) = 1, 2, 3,
  # 4, 5, phi(f) = 7, phi(g) = 8; gamma 0.9, weight 0.5.
  config = dict(SMALL, num_envs=1, rollout_length=4, gae_lambda=0.0,
                gamma=0.9, bootstrap_truncation=bootstrap)
  agent = agents.make('shaping', _info(), [0], config, sources=_sources(),
                      options={'source': 'reacher2/G1', 'weight': 0.5})
  assert agent.selected.tolist() == [0]
  agent.sources = [_FirstDim()]
  with torch.no_grad():  # A critic of 0 everywhere: returns = rewards.
    agent.critic.layers[-1].weight.zero_()
    agent.critic.layers[-1].bias.zero_()

  def state(phi):
    return np.concatenate([[phi], np.linspace(-0.5, 0.5, 10)])[None, None]

  nan = np.full((1, 1, 11), np.nan)
  steps = [  # (s, r, terminated, truncated, next, final)
      (1.0, 0.5, False, False, 2.0, None),
      (2.0, -1.0, False, True, 3.0, 7.0),
      (3.0, 0.25, True, False, 4.0, 8.0),
      (4.0, 1.0, False, False, 5.0, None)]
  for s, r, term, trunc, nxt, final in steps:
    obs = state(s)
    agent.act(obs)
    agent.observe(agents.core.Transition(
        obs=obs, actions=np.zeros((1, 1, 3)), reward=np.full((1, 1), r),
        terminated=np.full((1, 1), term), truncated=np.full((1, 1), trunc),
        next_obs=state(nxt), final_obs=nan if final is None else state(final)))
  # F = gamma phi(s') - phi(s): step 0, 0.9 * 2 - 1 = 0.8 (the next stored
  # state); step 1, the time limit: 0.9 * 7 - 2 = 4.3 (phi of the final
  # observation, not 0.9 * 3 - 2 of the next episode's first), or, where
  # the time limit counts as terminal, 0 - 2; step 2, terminal: 0 - 3 (not
  # 0.9 * 8 - 3 nor 0.9 * 4 - 3); step 3, 0.9 * 5 - 4 = 0.5 (the state
  # after the rollout). Shaped: r + 0.5 F.
  f_truncated = 4.3 if bootstrap else -2.0
  want = [0.5 + 0.5 * 0.8, -1.0 + 0.5 * f_truncated, 0.25 + 0.5 * -3.0,
          1.0 + 0.5 * 0.5]
  _, returns = agent.advantages(agent.rollout())
  np.testing.assert_allclose(returns[:, 0, 0], want, rtol=1e-12)


def test_weight_zero_is_ppo():
  venv, zero = _setup('shaping', [3], sources=_sources(),
                      options={'weight': 0.0})
  loop.train(zero, venv, 1, episodes=2, max_env_steps=48)
  venv, ppo = _setup('ppo', [3])
  loop.train(ppo, venv, 1, episodes=2, max_env_steps=48)
  for a, b in zip(zero.parameters(), ppo.parameters(), strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)

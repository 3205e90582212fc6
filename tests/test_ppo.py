"""PPO end to end: seed independence, bootstrapping, freezing, checkpoints."""

import os

import numpy as np
import pytest
import torch

import agents
import hetero_suite
from agents import checkpoint
from agents import core
from agents import loop

SMALL = {'num_envs': 2, 'rollout_length': 16, 'update_epochs': 2,
         'num_minibatches': 2}


def _setup(seeds, task='reacher2/g', config=SMALL):
  domain, goal = task.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, seeds,
                                          config['num_envs'])
  info = agents.TaskInfo(task, venv.state_spec.names, venv.action_spec.names)
  return venv, agents.make('ppo', info, seeds, config)


def test_seed_independence():
  """Seed 5 learns the same whether alone or batched with seeds 0 and 9."""
  venv, together = _setup([0, 5, 9])
  log_together = loop.train(together, venv, 3, episodes=6)
  venv, alone = _setup([5])
  log_alone = loop.train(alone, venv, 1, episodes=6)
  assert alone.num_updates[0] >= 3
  assert together.num_updates[1] == alone.num_updates[0]
  # Float tolerance: batched and single matmuls may round differently.
  np.testing.assert_allclose(log_together.returns[1], log_alone.returns[0],
                             rtol=1e-5)
  np.testing.assert_array_equal(log_together.success[1], log_alone.success[0])
  for a, b in zip(together.parameters(), alone.parameters(), strict=True):
    torch.testing.assert_close(a[1], b[0], rtol=1e-4, atol=1e-5)
  np.testing.assert_allclose(together.obs_norm.mean[1], alone.obs_norm.mean[0],
                             rtol=1e-5, atol=1e-7)
  # And the other seeds did learn something different.
  assert not torch.allclose(together.actor.layers[0].weight[0],
                            together.actor.layers[0].weight[1])


def _transition(agent, obs, reward, terminated, truncated, next_obs,
                final_obs):
  shape = (agent.num_seeds, agent.config.num_envs)
  return core.Transition(
      obs=obs, actions=None, reward=np.full(shape, reward),
      terminated=np.full(shape, terminated),
      truncated=np.full(shape, truncated), next_obs=next_obs,
      final_obs=final_obs)


def test_truncation_bootstraps_from_final_observation():
  # Without the running normaliser, V is the same function at every step.
  cfg = dict(SMALL, rollout_length=3, norm_obs=False)
  venv, agent = _setup([1], config=cfg)
  obs = venv.reset().reshape(1, 2, -1)
  other = obs + 0.5
  final = obs - 0.5
  nan = np.full_like(obs, np.nan)
  agent.act(obs)
  agent.observe(_transition(agent, obs, -1.0, False, False, other, nan))
  agent.act(other)
  agent.observe(_transition(agent, other, -1.0, False, True, obs, final))
  agent.act(obs)
  agent.observe(_transition(agent, obs, 1.0, True, False, other, final))
  rollout = agent.rollout()
  next_values = rollout.next_values
  np.testing.assert_allclose(next_values[0], agent.value(other), rtol=1e-6)
  np.testing.assert_allclose(next_values[1], agent.value(final), rtol=1e-6)
  adv, ret = agent.advantages(rollout)
  values = rollout.values
  np.testing.assert_allclose(values[0], agent.value(obs), rtol=1e-6)
  gamma = agent.config.gamma
  # Step 2 terminated: A = r - V(s), nothing bootstrapped.
  np.testing.assert_allclose(adv[2], 1.0 - values[2], rtol=1e-6)
  # Step 1 truncated: A = r + gamma V(final) - V(s), no GAE tail.
  np.testing.assert_allclose(
      adv[1], -1.0 + gamma * agent.value(final) - values[1], rtol=1e-6)
  np.testing.assert_allclose(ret, adv + values)


def test_frozen_run_does_not_change():
  venv, agent = _setup([0, 1])
  agent.freeze(np.array([True, False]))
  before = [p.detach().clone() for p in agent.parameters()]
  loop.train(agent, venv, 2, episodes=3)
  for b, p in zip(before, agent.parameters(), strict=True):
    torch.testing.assert_close(p[0], b[0], rtol=0, atol=0)
  assert not torch.equal(agent.actor.layers[0].weight[1], before[0][1])


def test_act_respects_bounds_and_is_deterministic_when_asked():
  venv, agent = _setup([0, 1])
  obs = venv.reset().reshape(2, 2, -1)
  actions = agent.act(obs)
  assert actions.shape == (2, 2, 2) and np.abs(actions).max() <= 1.0
  np.testing.assert_array_equal(agent.act(obs, deterministic=True),
                                agent.act(obs, deterministic=True))


def test_checkpoint_round_trip(tmp_path):
  venv, agent = _setup([3, 4])
  loop.train(agent, venv, 2, episodes=2)
  path = str(tmp_path / 'ppo.pt')
  agent.save(path)
  payload = torch.load(path, weights_only=True)  # Tensors and plain data.
  assert payload['state_names'] == list(venv.state_spec.names)
  assert payload['config']['rollout_length'] == 16
  assert set(payload['versions']) >= {'torch', 'mujoco', 'dm-control'}
  _, other = _setup([3, 4])
  other.restore(path)
  obs = venv.reset().reshape(2, 2, -1)
  np.testing.assert_array_equal(other.value(obs), agent.value(obs))
  np.testing.assert_array_equal(other.act(obs, deterministic=True),
                                agent.act(obs, deterministic=True))
  assert sorted(os.listdir(tmp_path)) == ['ppo.pt']  # No temp files.


def test_checkpoint_keeps_selected_runs(tmp_path):
  venv, agent = _setup([3, 4])
  loop.train(agent, venv, 2, episodes=2)
  path = str(tmp_path / 'one.pt')
  agent.save(path, seed_indices=[1])
  _, single = _setup([4])
  single.restore(path)
  obs = venv.reset().reshape(2, 2, -1)
  np.testing.assert_allclose(single.value(obs[1:]), agent.value(obs)[1:],
                             rtol=1e-6)


def test_checkpoint_that_does_not_fit_names_the_file(tmp_path):
  _, agent = _setup([0])
  path = str(tmp_path / 'reacher2.pt')
  agent.save(path)
  _, wrong = _setup([0], task='reacher3/g')
  with pytest.raises(ValueError, match=r'reacher2\.pt.*does not fit.*state'):
    wrong.restore(path)
  _, two = _setup([0, 1])
  with pytest.raises(ValueError, match='holds 1 runs'):
    two.restore(path)


def test_corrupt_missing_and_pickled_checkpoints(tmp_path):
  _, agent = _setup([0])
  corrupt = tmp_path / 'corrupt.pt'
  corrupt.write_bytes(b'not a checkpoint')
  with pytest.raises(ValueError, match='corrupt.pt'):
    agent.restore(str(corrupt))
  with pytest.raises(ValueError, match='does not exist'):
    agent.restore(str(tmp_path / 'missing.pt'))
  pickled = tmp_path / 'pickled.pt'
  torch.save({'format': checkpoint.FORMAT, 'x': _Evil()}, str(pickled))
  with pytest.raises(ValueError, match='pickled.pt.*tensor-only'):
    checkpoint.load(str(pickled))
  other = tmp_path / 'other.pt'
  torch.save({'a': torch.zeros(1)}, str(other))
  with pytest.raises(ValueError, match='not a hetero-suite checkpoint'):
    checkpoint.load(str(other))


class _Evil:
  """An object that `weights_only=True` must refuse to unpickle."""


def test_registry():
  assert 'ppo' in agents.registered_names()
  with pytest.raises(ValueError, match="Unknown agent 'nope'.*ppo"):
    agents.resolve('nope')
  with pytest.raises(ValueError, match='Cannot import'):
    agents.resolve('no_such_module_xyz:Agent')
  with pytest.raises(ValueError, match='callable'):
    agents.resolve('agents.core:FORMAT_NOT_THERE')


def test_bad_config_keys():
  with pytest.raises(ValueError, match=r"Unknown PPOConfig keys \['lr'\].*valid"):
    agents.PPOConfig.from_any({'lr': 1e-3})
  with pytest.raises(ValueError, match='num_minibatches'):
    agents.PPOConfig(num_envs=3, rollout_length=5, num_minibatches=4)


@pytest.mark.parametrize('shape', [(2, 11), (11,), (1, 2, 11), (2, 2, 9)])
def test_act_names_the_expected_shape(shape):
  _, agent = _setup([0, 1], task='reacher3/g')
  with pytest.raises(ValueError, match=r'\[R, B, obs_dim\] = \[2, B, 11\]'):
    agent.act(np.zeros(shape))


def test_time_limit_as_terminal_bootstraps_nothing():
  # bootstrap_truncation=False (a reading of the paper): a truncated step's
  # one-step advantage is r - V(s), as at a termination.
  cfg = dict(SMALL, rollout_length=2, norm_obs=False, gae_lambda=0.0,
             bootstrap_truncation=False)
  venv, agent = _setup([1], config=cfg)
  obs = venv.reset().reshape(1, 2, -1)
  nan = np.full_like(obs, np.nan)
  agent.act(obs)
  agent.observe(_transition(agent, obs, -1.0, False, True, obs + 0.5,
                            obs - 0.5))
  agent.act(obs + 0.5)
  agent.observe(_transition(agent, obs + 0.5, -1.0, False, False, obs, nan))
  rollout = agent.rollout()
  assert rollout.terminated[0].all() and not rollout.truncated.any()
  adv, ret = agent.advantages(rollout)
  np.testing.assert_allclose(adv[0], -1.0 - rollout.values[0], rtol=1e-6)
  # The next step bootstraps as usual: A = r + gamma V(s') - V(s).
  np.testing.assert_allclose(
      adv[1], -1.0 + agent.config.gamma * agent.value(obs)
      - rollout.values[1], rtol=1e-6)
  np.testing.assert_allclose(ret, adv + rollout.values)

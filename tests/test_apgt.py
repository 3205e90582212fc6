"""The transfer agent: eqs. 10-13 by hand, selection, alpha = 0 is PPO."""

import dataclasses

import numpy as np
import pytest
import torch

import agents
import hetero_suite
from agents import loop
from agents.apgt import selection
from agents.apgt import transfer
from agents.ppo.agent import Rollout
import baselines

SOURCES = [(t, baselines.source_path(t))
           for t in baselines.SOURCE_TASKS]
SMALL = {'num_envs': 2, 'rollout_length': 16, 'update_epochs': 2,
         'num_minibatches': 2}


def test_minmax_normalize_eq10():
  np.testing.assert_allclose(selection.minmax_normalize([1.0, 2.0, 3.0]),
                             [0.0, 0.5, 1.0])
  np.testing.assert_allclose(selection.minmax_normalize([-4.0, 0.0, 4.0]),
                             [0.0, 0.5, 1.0])
  # A constant sequence must not divide by zero.
  np.testing.assert_array_equal(selection.minmax_normalize([5.0, 5.0]),
                                [0.0, 0.0])


def test_distance_hand_worked():
  # Norm([0, 1, 1]) = [0, 1, 1]; Norm([1, 2, 3]) = [0, .5, 1]: distance .5.
  assert selection.sequence_distance([0.0, 1.0, 1.0],
                                     [1.0, 2.0, 3.0]) == pytest.approx(0.5)


def test_selection_is_invariant_to_affine_critics():
  rng = np.random.default_rng(0)
  target = rng.normal(size=(2, 50))                  # R = 2 runs, K = 50.
  affine = 3.0 * target - 7.0                        # Same shape: D = 0.
  other = rng.normal(size=(2, 50))
  selected, distances = selection.select_source(
      np.stack([other, affine, -target]), target)
  np.testing.assert_array_equal(selected, [1, 1])
  np.testing.assert_allclose(distances[1], 0.0, atol=1e-12)


def test_archive_is_fifo():
  archive = selection.Archive(1, 1, capacity=4)
  archive.add(np.array([[[1.0], [2.0], [3.0]]]))
  archive.add(np.array([[[4.0], [5.0], [6.0]]]))
  np.testing.assert_array_equal(archive.states[0, :, 0], [3, 4, 5, 6])
  with pytest.raises(ValueError, match='K must be >= 1'):
    selection.Archive(1, 1, 0)


def test_eqs_11_to_13_hand_worked():
  # One step, gamma 0.9: A_T = 1 + .9 * 2 - 1 = 1.8 (eq. 11);
  # A_S = 1 + .9 * 5 - 3 = 2.5 (eq. 12); alpha .25: .625 + 1.35 (eq. 13).
  unread = {f.name: None for f in dataclasses.fields(Rollout)}
  rollout = Rollout(**dict(unread, rewards=np.array([1.0]),
                           values=np.array([1.0]),
                           next_values=np.array([2.0]),
                           terminated=np.array([False]),
                           truncated=np.array([True])))
  args = dict(rollout=rollout, source_values=np.array([3.0]),
              source_next_values=np.array([5.0]), alpha=0.25, gamma=0.9,
              gae_lambda=0.95)
  adv, ret = transfer.transfer_advantages(mode='one_step', **args)
  np.testing.assert_allclose(adv, [0.25 * 2.5 + 0.75 * 1.8])
  np.testing.assert_allclose(ret, [1.8 + 1.0])  # The target critic's.
  adv_gae, _ = transfer.transfer_advantages(mode='gae', **args)
  np.testing.assert_allclose(adv_gae, adv)  # One step: GAE = TD error.
  # A termination: no bootstrap for either critic.
  args.update(rollout=dataclasses.replace(
      rollout, terminated=np.array([True]), truncated=np.array([False])))
  adv, _ = transfer.transfer_advantages(mode='one_step', **args)
  np.testing.assert_allclose(adv, [0.25 * (1 - 3) + 0.75 * (1 - 1)])
  assert transfer.total_advantage(4.0, 0.0, 1.0) == 4.0
  with pytest.raises(ValueError, match='alpha'):
    transfer.total_advantage(1.0, 1.0, 1.5)
  with pytest.raises(ValueError, match="'gae' or 'one_step'"):
    transfer.transfer_advantages(mode='nope', **args)


def _setup(method, seeds, task='reacher3/g', **kwargs):
  domain, goal = task.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, seeds,
                                          SMALL['num_envs'])
  info = agents.TaskInfo(task, venv.state_spec.names, venv.action_spec.names)
  return venv, agents.make(method, info, seeds, SMALL, **kwargs)


def test_alpha_zero_is_exactly_ppo():
  venv, ppo = _setup('ppo', [3])
  log_ppo = loop.train(ppo, venv, 1, episodes=4)
  venv, apgt = _setup('apgt', [3], sources=SOURCES, alpha=0.0)
  log_apgt = loop.train(apgt, venv, 1, episodes=4)
  np.testing.assert_array_equal(log_apgt.returns, log_ppo.returns)
  for a, b in zip(apgt.parameters(), ppo.parameters(), strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)


def test_alpha_changes_the_update():
  venv, apgt = _setup('apgt', [3], sources=SOURCES, alpha=1.0)
  loop.train(apgt, venv, 1, episodes=4)
  _, ppo = _setup('ppo', [3])
  venv, _ = _setup('ppo', [3])
  loop.train(ppo, venv, 1, episodes=4)
  assert not torch.equal(apgt.actor.layers[0].weight, ppo.actor.layers[0].weight)


def test_update_logs_selection_and_distances():
  venv, apgt = _setup('apgt', [0, 1], sources=SOURCES, alpha=0.5)
  seen = []
  loop.train(apgt, venv, 2, episodes=3, on_update=lambda m, d: seen.append(m))
  assert seen
  m = seen[0]
  assert m['selection/source'].shape == (2,)
  assert set(m['selection/source']) <= {0, 1, 2, 3}
  for sid, _ in SOURCES:
    assert m[f'selection/distance/{sid}'].shape == (2,)
  # 2 envs x 16 steps per update, up to K = 1024 states.
  assert apgt.archive.states.shape == (2, min(1024, 32 * len(seen)), 11)


def test_sources_see_states_in_their_own_layout():
  _, apgt = _setup('apgt', [0], sources=SOURCES[:1], alpha=0.5)
  source = apgt.sources[0]
  # reacher3 -> reacher2: the third joint's cos and sin are dropped.
  np.testing.assert_array_equal(source.state_index,
                                [0, 1, 3, 4, 6, 7, 8, 9, 10])
  np.testing.assert_array_equal(source.action_index, [0, 1])
  obs = np.random.default_rng(0).normal(size=(5, 11))
  z = (obs[:, source.state_index] - source.obs_norm.mean[0]) / np.sqrt(
      source.obs_norm.var[0] + 1e-8)
  # The default, 'clip': every dim through the source's normaliser.
  with torch.no_grad():
    expected = source.critic(torch.as_tensor(
        np.clip(z, -10, 10)[None], dtype=torch.float32))[0, :, 0]
  np.testing.assert_allclose(source.value(obs), expected.double().numpy(),
                             rtol=1e-6)
  z[:, source.constant_dims] = 0.0  # 'mean': the dims it never saw vary.
  with torch.no_grad():
    expected = source.critic(torch.as_tensor(
        np.clip(z, -10, 10)[None], dtype=torch.float32))[0, :, 0]
  np.testing.assert_allclose(
      source.with_constant_inputs('mean').value(obs),
      expected.double().numpy(), rtol=1e-6)


def test_source_dim_the_target_lacks_is_a_clear_error(tmp_path):
  venv, ppo = _setup('ppo', [0])  # A reacher3 model...
  path = str(tmp_path / 'reacher3.pt')
  ppo.save(path)
  with pytest.raises(ValueError, match=r'reacher3/g.*joint_cos/2'):
    _setup('apgt', [0], task='reacher2/g', sources=[('reacher3/g', path)])
  with pytest.raises(ValueError, match='holds 1 runs|at least one source'):
    _setup('apgt', [0], sources=[])
  with pytest.raises(ValueError, match=r"Unknown APGTOptions keys \['K'\]"):
    _setup('apgt', [0], sources=SOURCES, options={'K': 3})


def _reacher3_gprime_source(task_id='reacher2/G1'):
  from agents.sources import SourceModel  # pylint: disable=import-outside-toplevel
  env = hetero_suite.load('reacher3', 'g_prime')
  spec = hetero_suite.state_spec(env)
  names = hetero_suite.action_spec(env).names
  return env, spec, SourceModel(task_id, baselines.source_path(task_id),
                                spec.names, names)


def test_source_constant_dims_are_the_fixed_goal():
  _, _, source = _reacher3_gprime_source()
  constant = [n for n, c in zip(source.state_names, source.constant_dims,
                                strict=True) if c]
  # A G1 source saw one goal, and the planar arm's to_goal/z is always 0.
  assert constant == ['goal/x', 'goal/y', 'to_goal/z']


def test_source_constant_inputs_clip_vs_mean():
  env, spec, source = _reacher3_gprime_source()
  assert source.constant_inputs == 'clip'  # As loaded: the default.
  obs = spec.flatten(env.reset().observation)[None]
  clip = source
  z_clip, _ = clip._inputs(obs)  # pylint: disable=protected-access
  mean = source.with_constant_inputs('mean')
  z_mean, _ = mean._inputs(obs)  # pylint: disable=protected-access
  goal = [source.state_names.index('goal/x'),
          source.state_names.index('goal/y')]
  # g' is 45 degrees from G1: as trained, both goal dims hit the clip.
  np.testing.assert_array_equal(z_clip[0, 0, goal].abs().numpy(), [10, 10])
  np.testing.assert_array_equal(z_mean[0, 0, goal].numpy(), [0, 0])
  varying = ~source.constant_dims
  np.testing.assert_array_equal(z_clip[0, 0, varying], z_mean[0, 0, varying])
  assert source.constant_inputs == 'clip'  # The copy left it alone.
  assert mean.critic is source.critic
  with pytest.raises(ValueError, match="Unknown source constant-inputs mode "
                     "'zero'; valid: clip, mean, centre"):
    source.with_constant_inputs('zero')


def test_apgt_source_constants_option():
  _, apgt = _setup('apgt', [0], sources=SOURCES[:1], alpha=0.5)
  assert apgt.sources[0].constant_inputs == 'clip'  # The default.
  _, apgt = _setup('apgt', [0], sources=SOURCES[:1], alpha=0.5,
                   options={'source_constants': 'mean'})
  assert apgt.sources[0].constant_inputs == 'mean'
  with pytest.raises(ValueError, match='source_constants must be one of '
                     "clip, mean, centre, got 'zero'"):
    _setup('apgt', [0], sources=SOURCES[:1],
           options={'source_constants': 'zero'})

"""PTF against hand-worked numbers; with c1 = 0 its actor learns as PPO's."""

import math

import numpy as np
import pytest
import torch

import agents
import baselines
import hetero_suite
from agents import loop
from agents.ptf import learning

SOURCES = [(t, baselines.source_path(t)) for t in baselines.SOURCE_TASKS]
SMALL = {'num_envs': 2, 'rollout_length': 16, 'update_epochs': 2,
         'num_minibatches': 2}


def test_option_value_target_hand_worked():
  # Q'(s') = [1, 3], Q(s') = [2, 0]: o* = 0 (online argmax), Q'(s', o*) = 1.
  # U = [.5 * 1 + .5 * 1, .8 * 3 + .2 * 1] = [1, 2.6]; r = 1, gamma = .9.
  target = learning.option_value_target(
      torch.tensor([1.0, 1.0]), torch.tensor([False, True]),
      torch.tensor([[1.0, 3.0]] * 2), torch.tensor([[2.0, 0.0]] * 2),
      torch.tensor([[0.5, 0.2]] * 2), 0.9)
  torch.testing.assert_close(target, torch.tensor([[1.9, 3.34], [1.0, 1.0]]))


def test_termination_loss_hand_worked():
  q = torch.tensor([[1.0, 3.0, 2.0]])
  beta = torch.tensor([0.4], requires_grad=True)
  # xi = .5: .4 * (1 - 3 + .5) = -.6.
  loss = learning.termination_loss(beta, q, torch.tensor([0]), xi=0.5)
  assert loss.item() == pytest.approx(-0.6)
  # Adaptive xi = .8 * (3 - 2): .4 * (1 - 3 + .8) = -.48.
  loss = learning.termination_loss(beta, q, torch.tensor([0]))
  assert loss.item() == pytest.approx(-0.48)
  loss.backward()  # A worse option: descent raises beta.
  assert beta.grad.item() < 0


def test_distillation_weight_schedule():
  w = learning.distillation_weight([0, 6000, 12000], c1=1e-3, c3=5e-4)
  np.testing.assert_allclose(w, [1e-3 * (1 + math.tanh(3)) / 2, 5e-4,
                                 1e-3 * (1 + math.tanh(-3)) / 2])
  assert (np.diff(learning.distillation_weight(np.arange(0, 20000, 500),
                                               1e-3, 5e-4)) < 0).all()


def test_agreement_rule():
  mean, std = np.array([0.0, 0.0]), np.array([0.2, 0.4])
  assert not learning.agrees(np.array([0.1, 0.5]), mean, std)
  assert learning.agrees(np.array([0.1, 0.5]), mean, np.array([0.2, 0.6]))
  np.testing.assert_array_equal(
      learning.agrees(np.array([[0.1, 0.1], [0.3, 0.0]]), mean, std),
      [True, False])


def test_gaussian_cross_entropy_is_entropy_plus_kl():
  p = torch.distributions.Normal(torch.tensor([0.3, -1.0]),
                                 torch.tensor([0.5, 2.0]))
  q = torch.distributions.Normal(torch.tensor([0.0, 0.5]),
                                 torch.tensor([1.0, 0.7]))
  got = learning.gaussian_cross_entropy(p.mean, p.stddev, q.mean,
                                        torch.log(q.stddev))
  expected = (p.entropy() + torch.distributions.kl_divergence(p, q)).sum()
  assert got.item() == pytest.approx(expected.item(), rel=1e-6)


def _setup(method, seeds, **kwargs):
  venv = hetero_suite.VectorEnv.for_seeds('reacher3', 'g', seeds,
                                          SMALL['num_envs'])
  info = agents.TaskInfo('reacher3/g', venv.state_spec.names,
                         venv.action_spec.names)
  return venv, agents.make(method, info, seeds, SMALL, **kwargs)


def test_c1_zero_learns_exactly_as_ppo():
  venv, ppo = _setup('ppo', [4])
  log_ppo = loop.train(ppo, venv, 1, episodes=4)
  venv, ptf = _setup('ptf', [4], sources=SOURCES,
                     options={'c1': 0.0, 'learning_starts': 10})
  log_ptf = loop.train(ptf, venv, 1, episodes=4)
  assert ptf.option_updates > 0  # Options did learn meanwhile.
  np.testing.assert_array_equal(log_ptf.returns, log_ppo.returns)
  for a, b in zip(ptf.parameters(), ppo.parameters(), strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)


def test_ptf_runs_and_logs_option_choices():
  venv, ptf = _setup('ptf', [0, 1], sources=SOURCES,
                     options={'learning_starts': 10})
  seen = []
  loop.train(ptf, venv, 2, episodes=3, on_update=lambda m, d: seen.append(m))
  counts = seen[0]['selection/counts']
  assert counts.shape == (2, 4) and counts.sum() >= 4
  assert (ptf.running >= 0).all()
  assert (seen[-1]['losses/extra'] > 0).all()  # Distillation is on.


def test_bad_options():
  with pytest.raises(ValueError, match=r"Unknown PTFOptions keys \['nope'\]"):
    _setup('ptf', [0], sources=SOURCES, options={'nope': 1})
  with pytest.raises(ValueError, match='at least one source'):
    _setup('ptf', [0], sources=[])
  with pytest.raises(ValueError, match="source_constants must be one of "
                     "clip, mean, centre, got 'x'"):
    _setup('ptf', [0], sources=SOURCES, options={'source_constants': 'x'})


def test_source_constants_option():
  _, ptf = _setup('ptf', [0], sources=SOURCES)
  assert {s.constant_inputs for s in ptf.sources} == {'clip'}  # Default.
  _, ptf = _setup('ptf', [0], sources=SOURCES,
                  options={'source_constants': 'mean'})
  assert {s.constant_inputs for s in ptf.sources} == {'mean'}


def test_masked_cross_entropy_keeps_the_driven_dims():
  p_mean, p_std = torch.tensor([0.3, -1.0, 9.0]), torch.tensor([0.5, 2.0, 1.0])
  q_mean, q_log_std = torch.tensor([0.0, 0.5, 0.0]), torch.tensor([0.1, 0.2,
                                                                   0.3])
  mask = torch.tensor([1.0, 0.0, 1.0])
  got = learning.gaussian_cross_entropy(p_mean, p_std, q_mean, q_log_std,
                                        mask=mask)
  keep = torch.tensor([0, 2])
  expected = learning.gaussian_cross_entropy(p_mean[keep], p_std[keep],
                                             q_mean[keep], q_log_std[keep])
  assert got.item() == pytest.approx(expected.item(), rel=1e-6)


def test_sources_of_different_arms_drive_their_own_dims():
  # The ladder's mix: a reacher2 source drives motors 0-1 of an insert5,
  # an insert3 source motors 0-2.
  sources = [(t, baselines.source_path(
                 t, baselines.shipped_sources_dir('paper')))
             for t in ('reacher2/G1', 'insert3/g')]
  venv = hetero_suite.VectorEnv.for_seeds('insert5', 'g', [0], 2)
  info = agents.TaskInfo('insert5/g', venv.state_spec.names,
                         venv.action_spec.names)
  ptf = agents.make('ptf', info, [0], SMALL, sources=sources,
                    options={'learning_starts': 10})
  seen = []
  loop.train(ptf, venv, 1, episodes=3, on_update=lambda m, d: seen.append(m))
  assert (seen[-1]['losses/extra'] > 0).all()
  mask = ptf._targets['src_mask']  # pylint: disable=protected-access
  drives = {(1, 1, 0, 0, 0), (1, 1, 1, 0, 0)}
  assert {tuple(m) for m in mask.reshape(-1, 5).astype(int)} <= drives
  assert len({tuple(m) for m in mask.reshape(-1, 5).astype(int)}) == 2

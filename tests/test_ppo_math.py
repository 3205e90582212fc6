"""PPO's math against hand-worked numbers."""

import math

import numpy as np
import pytest
import torch

from agents import networks
from agents.normalizer import RunningNormalizer
from agents.ppo import learning

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)  # 0.918939


def test_gaussian_log_prob_sums_over_action_dims():
  mean = torch.zeros(2)
  log_std = torch.zeros(2)
  # Each dim: -0.5 z^2 - log_std - log sqrt(2 pi); z = (1, 0).
  got = learning.gaussian_log_prob(mean, log_std, torch.tensor([1.0, 0.0]))
  assert got.item() == pytest.approx(-0.5 - 2 * LOG_SQRT_2PI)
  # std 2 in dim 1: z = 1 / 2, -log 2 more.
  got = learning.gaussian_log_prob(mean, torch.tensor([0.0, math.log(2)]),
                                   torch.tensor([0.0, 1.0]))
  assert got.item() == pytest.approx(-0.125 - math.log(2) - 2 * LOG_SQRT_2PI)
  ref = torch.distributions.Normal(mean, torch.tensor([1.0, 2.0]))
  assert got.item() == pytest.approx(
      ref.log_prob(torch.tensor([0.0, 1.0])).sum().item())


def test_gaussian_entropy():
  got = learning.gaussian_entropy(torch.tensor([0.0, math.log(2)]))
  assert got.item() == pytest.approx(2 * (0.5 + LOG_SQRT_2PI) + math.log(2))


def test_gae_termination_cuts_truncation_bootstraps():
  # gamma 0.9, lambda 0.5. Step 1 is truncated (V(final obs) = 4 is
  # bootstrapped, the recursion stops); step 2 terminates (no bootstrap).
  rewards = np.array([1.0, 2.0, 3.0])
  values = np.array([0.5, 1.0, 1.5])
  next_values = np.array([1.0, 4.0, 2.0])
  terminated = np.array([False, False, True])
  truncated = np.array([False, True, False])
  deltas = learning.td_errors(rewards, values, next_values, terminated, 0.9)
  # 1 + .9 * 1 - .5; 2 + .9 * 4 - 1; 3 + 0 - 1.5.
  np.testing.assert_allclose(deltas, [1.4, 4.6, 1.5])
  adv, ret = learning.compute_gae(rewards, values, next_values, terminated,
                                  truncated, 0.9, 0.5)
  # A2 = 1.5; A1 = 4.6 (done: no A2 term); A0 = 1.4 + .45 * 4.6.
  np.testing.assert_allclose(adv, [3.47, 4.6, 1.5])
  np.testing.assert_allclose(ret, [3.97, 5.6, 3.0])


def test_gae_lambda_one_is_discounted_return_minus_value():
  rewards = np.array([1.0, 1.0, 1.0])
  values = np.array([0.2, 0.1, 0.3])
  next_values = np.array([0.1, 0.3, 10.0])  # V(s_3) = 10 bootstraps.
  no = np.zeros(3, dtype=bool)
  adv, _ = learning.compute_gae(rewards, values, next_values, no, no, 0.5,
                                1.0)
  # A0 = 1 + .5 + .25 + .125 * 10 - .2.
  assert adv[0] == pytest.approx(1.75 + 1.25 - 0.2)


def test_gae_batched_axes():
  rewards = np.ones((4, 2, 3))
  z = np.zeros((4, 2, 3))
  no = np.zeros((4, 2, 3), dtype=bool)
  adv, _ = learning.compute_gae(rewards, z, z, no, no, 0.9, 0.95)
  assert adv.shape == (4, 2, 3)
  np.testing.assert_allclose(adv[:, 0, 0], adv[:, 1, 2])


def test_clipped_surrogate_loss_hand_worked():
  old = torch.zeros(2)
  new = torch.log(torch.tensor([1.5, 0.5]))
  adv = torch.tensor([2.0, -2.0])
  # A = 2, ratio 1.5: max(-3, -2 * 1.2) = -2.4.
  # A = -2, ratio 0.5: max(1, 2 * 0.8) = 1.6.
  got = learning.clipped_surrogate_loss(new, old, adv, 0.2)
  assert got.item() == pytest.approx((-2.4 + 1.6) / 2)


def test_positive_advantage_raises_the_action_probability():
  new = torch.zeros(1, requires_grad=True)
  learning.clipped_surrogate_loss(new, torch.zeros(1), torch.tensor([1.0]),
                                  0.2).backward()
  assert new.grad.item() < 0  # Descent increases log pi.


def test_value_loss_and_advantage_normalisation():
  assert learning.value_loss(torch.tensor([1.0, 2.0]),
                             torch.tensor([0.0, 4.0])).item() == 1.25
  got = learning.normalize_advantages(torch.tensor([[1.0, 2.0, 3.0],
                                                    [10.0, 10.0, 40.0]]))
  np.testing.assert_allclose(got[0].numpy(), [-1, 0, 1], atol=1e-6)
  assert got[1].mean().item() == pytest.approx(0.0, abs=1e-6)


def test_per_seed_grad_clip():
  p = torch.nn.Parameter(torch.zeros(2, 2))
  p.grad = torch.tensor([[3.0, 4.0], [0.1, 0.2]])
  norms = networks.per_seed_grad_clip_([p], 1.0)
  np.testing.assert_allclose(norms.numpy(), [5.0, math.sqrt(0.05)], rtol=1e-6)
  np.testing.assert_allclose(p.grad[0].numpy(), [0.6, 0.8], rtol=1e-5)
  np.testing.assert_allclose(p.grad[1].numpy(), [0.1, 0.2])  # Untouched.


def test_running_normalizer_matches_full_statistics():
  rng = np.random.RandomState(0)
  data = rng.normal(3.0, 2.0, size=(2, 300, 4))
  norm = RunningNormalizer(2, 4)
  for chunk in np.split(data, 3, axis=1):
    norm.update(chunk)
  np.testing.assert_allclose(norm.mean, data.mean(1), rtol=1e-5)
  np.testing.assert_allclose(norm.var, data.var(1), rtol=1e-4)
  z = norm.normalize(data)
  np.testing.assert_allclose(z.mean(1), 0.0, atol=1e-4)
  before = norm.mean.copy()
  norm.update(data[:, :10] + 100, mask=np.array([False, True]))
  np.testing.assert_array_equal(norm.mean[0], before[0])
  assert (norm.mean[1] > before[1]).all()
  assert np.abs(norm.normalize(data * 1e6)).max() <= norm.clip


def test_batched_linear_equals_per_seed_linear():
  gens = [torch.Generator().manual_seed(s) for s in (1, 2)]
  layer = networks.BatchedLinear(gens, 3, 2, gain=1.0)
  x = torch.randn(2, 5, 3)
  out = layer(x)
  for r in range(2):
    torch.testing.assert_close(out[r], x[r] @ layer.weight[r] + layer.bias[r])

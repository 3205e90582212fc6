"""PPO's math as pure functions (Schulman et al. 2017; CleanRL's names).

Every function takes arrays with any leading batch axes unless stated, and
is tested against hand-worked numbers in `tests/test_ppo_math.py`.
"""

import math

import numpy as np
import torch

LOG_SQRT_2PI = 0.5 * math.log(2 * math.pi)


def gaussian_log_prob(mean, log_std, actions):
  """log pi(a|s) of a diagonal Gaussian, summed over the action dims.

  The sum matters: the policy's probability of an N-dim action is the
  product of the per-dim densities.
  """
  z = (actions - mean) / torch.exp(log_std)
  return (-0.5 * z.pow(2) - log_std - LOG_SQRT_2PI).sum(-1)


def gaussian_entropy(log_std):
  """Entropy of a diagonal Gaussian, summed over the action dims."""
  return (log_std + 0.5 + LOG_SQRT_2PI).sum(-1)


def td_errors(rewards, values, next_values, terminated, gamma):
  """delta_t = r_t + gamma * V(s_{t+1}) * (1 - terminated_t) - V(s_t).

  `next_values[t]` is V of the true next state: of the final observation
  where the episode was truncated (the time limit is not a terminal state,
  so it is bootstrapped), ignored where it terminated (no value after a
  terminal state). This is also the one-step advantage of eqs. (11)-(12).
  """
  not_terminal = 1.0 - np.asarray(terminated, dtype=np.float64)
  return rewards + gamma * next_values * not_terminal - values


def compute_gae(rewards, values, next_values, terminated, truncated, gamma,
                gae_lambda):
  """Generalised advantage estimation over a rollout, time on axis 0.

  A_t = delta_t + gamma * lambda * (1 - done_t) * A_{t+1}, with
  done_t = terminated_t or truncated_t: the sum never runs across an episode
  boundary, while `delta_t` (see `td_errors`) bootstraps a truncation.
  A_T = 0 past the rollout's end, whose last delta already bootstraps from
  V(s_T).

  Args:
    rewards, values, next_values: [T, ...].
    terminated, truncated: [T, ...] bool.
    gamma: discount. gae_lambda: GAE's lambda.

  Returns:
    (advantages, returns) [T, ...], returns = advantages + values (the
    critic's regression target).
  """
  deltas = td_errors(rewards, values, next_values, terminated, gamma)
  return gae_from_deltas(deltas, terminated, truncated, gamma, gae_lambda,
                         values)


def gae_from_deltas(deltas, terminated, truncated, gamma, gae_lambda, values):
  """The GAE recursion on precomputed TD errors (see `compute_gae`)."""
  done = np.logical_or(terminated, truncated).astype(np.float64)
  advantages = np.zeros_like(deltas)
  running = np.zeros_like(deltas[0])
  for t in reversed(range(deltas.shape[0])):
    running = deltas[t] + gamma * gae_lambda * (1.0 - done[t]) * running
    advantages[t] = running
  return advantages, advantages + values


def normalize_advantages(advantages, eps=1e-8):
  """Per-row standardisation over the last axis (one row per run)."""
  mean = advantages.mean(-1, keepdim=True)
  std = advantages.std(-1, keepdim=True)
  return (advantages - mean) / (std + eps)


def clipped_surrogate_loss(new_log_prob, old_log_prob, advantages, clip_coef):
  """PPO's clipped objective, as a loss to minimise, mean over the last axis.

  L = mean(max(-A * ratio, -A * clip(ratio, 1 - eps, 1 + eps))), with
  ratio = exp(new_log_prob - old_log_prob). A positive advantage raises the
  action's probability.
  """
  ratio = torch.exp(new_log_prob - old_log_prob)
  unclipped = -advantages * ratio
  clipped = -advantages * torch.clamp(ratio, 1 - clip_coef, 1 + clip_coef)
  return torch.maximum(unclipped, clipped).mean(-1)


def value_loss(values, returns):
  """0.5 * mean squared error to the GAE returns, mean over the last axis."""
  return 0.5 * (values - returns).pow(2).mean(-1)


def sample_mean(x, valid=None):
  """Mean over the last axis [R, M] -> [R], or over the samples where
  `valid` [R, M] is 1 (a run's segment on the segments loop)."""
  if valid is None:
    return x.mean(-1)
  return (x * valid).sum(-1) / valid.sum(-1).clamp(min=1.0)

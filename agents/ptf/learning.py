"""PTF's option learning and distillation as pure functions (Yang et al.,
IJCAI 2020, "Efficient Deep Reinforcement Learning via Adaptive Policy
Transfer"; our reading of the authors' `alg/PTF_PPO.py`)."""

import numpy as np
import torch

from agents.ppo import learning


def option_value_target(reward, done, q_target_next, q_online_next,
                        beta_next, gamma):
  """Intra-option Q-learning target for every option o, [..., N].

  U(s', o) = (1 - beta(s', o)) Q'(s', o) + beta(s', o) Q'(s', o*),
  o* = argmax_o' Q(s', o') (the online net picks, the target net values it),
  and the target is r + gamma * (1 - done) * U(s', o).

  Args:
    reward, done: [...].
    q_target_next: Q'(s', .) of the target network, [..., N].
    q_online_next: Q(s', .) of the online network, [..., N].
    beta_next: beta(s', .), [..., N].
    gamma: discount.
  """
  best = q_online_next.argmax(-1, keepdim=True)
  q_best = torch.gather(q_target_next, -1, best)
  u_next = (1 - beta_next) * q_target_next + beta_next * q_best
  not_done = (1.0 - done.float()).unsqueeze(-1)
  return reward.unsqueeze(-1) + gamma * not_done * u_next


def adaptive_xi(q_next):
  """The authors' adaptive margin: 0.8 (max Q - second-largest Q), [...].

  With a single option there is no second-best: the margin is 0.
  """
  if q_next.shape[-1] < 2:
    return torch.zeros(q_next.shape[:-1])
  top2 = torch.topk(q_next, 2, dim=-1).values
  return 0.8 * (top2[..., 0] - top2[..., 1])


def termination_loss(beta_next_o, q_next, option, xi=None):
  """beta(s', o) * stopgrad(Q(s', o) - max_o' Q(s', o') + xi), per sample.

  Minimising it lowers beta where the running option is (almost) the best
  and raises it where another option is better by more than xi. `xi` None
  uses `adaptive_xi`.
  """
  q_o = torch.gather(q_next, -1, option.unsqueeze(-1)).squeeze(-1)
  margin = adaptive_xi(q_next) if xi is None else xi
  advantage = (q_o - q_next.max(-1).values + margin).detach()
  return beta_next_o * advantage


def distillation_weight(episode, c1, c3):
  """c1 * (1 + tanh(3 - c3 * episode)) / 2: starts near c1, decays to 0."""
  return c1 * (1.0 + np.tanh(3.0 - c3 * np.asarray(episode, dtype=np.float64))
               ) / 2.0


def agrees(action, mean, std):
  """Whether every action dim lies within the source's mean +- std.

  Args:
    action: [..., A_S] the executed action on the source's dims.
    mean, std: [..., A_S] the source policy's Gaussian.
  """
  return np.all(np.abs(action - mean) <= std, axis=-1)


def gaussian_cross_entropy(p_mean, p_std, q_mean, q_log_std, mask=None):
  """H(p, q) = -E_p[log q] of diagonal Gaussians, summed over the last axis.

  Per dim: log sigma_q + (sigma_p^2 + (mu_p - mu_q)^2) / (2 sigma_q^2) +
  log sqrt(2 pi). `mask` (0/1, the shape of the dims) keeps only the dims
  where p is defined (a source drives only some of the target's motors).
  """
  q_var = torch.exp(2 * q_log_std)
  per_dim = (q_log_std + (p_std ** 2 + (p_mean - q_mean) ** 2) / (2 * q_var)
             + learning.LOG_SQRT_2PI)
  if mask is not None:
    per_dim = per_dim * mask
  return per_dim.sum(-1)

"""MLPs whose parameters carry a leading seed axis: R runs in one matmul.

A `BatchedLinear` holds weights [R, in, out] and computes
`x[r] @ W[r] + b[r]` for every run r with one `torch.baddbmm`, so 20 seeds
cost about as much as one on a CPU. Each run's parameters are initialised
from its own generator, and gradients of a sum of per-run losses reach each
run's parameters from its own loss alone: runs stay independent.
"""

import math
from typing import Sequence

import torch
from torch import nn


class BatchedLinear(nn.Module):
  """R independent affine maps: [R, N, in] -> [R, N, out]."""

  def __init__(self, generators: Sequence[torch.Generator], in_dim: int,
               out_dim: int, gain: float):
    super().__init__()
    weights = []
    for g in generators:
      w = torch.empty(out_dim, in_dim)
      # Orthogonal init with the gains CleanRL's PPO uses (sqrt 2 hidden,
      # 0.01 policy mean, 1 value), each run from its own generator.
      nn.init.orthogonal_(w, gain=gain, generator=g)
      weights.append(w.T)
    self.weight = nn.Parameter(torch.stack(weights))          # [R, in, out]
    self.bias = nn.Parameter(torch.zeros(len(generators), 1, out_dim))

  def forward(self, x):
    return torch.baddbmm(self.bias, x, self.weight)


class BatchedMLP(nn.Module):
  """`num_layers` linear layers with a ReLU after each but the last
  (Table II: 3 layers, 64 hidden units)."""

  def __init__(self, generators, in_dim, out_dim, hidden=64, num_layers=3,
               out_gain=1.0):
    super().__init__()
    dims = [in_dim] + [hidden] * (num_layers - 1) + [out_dim]
    gains = [math.sqrt(2)] * (num_layers - 1) + [out_gain]
    self.layers = nn.ModuleList(
        BatchedLinear(generators, a, b, g)
        for a, b, g in zip(dims[:-1], dims[1:], gains, strict=True))

  def forward(self, x):
    # The layers' products inline: the same ops as calling each layer, without
    # a Module call per layer (a few microseconds each, on every act).
    *hidden, last = self.layers
    for layer in hidden:
      x = torch.relu(torch.baddbmm(layer.bias, x, layer.weight))
    return torch.baddbmm(last.bias, x, last.weight)


  def forward_runs(self, x, runs):
    """The networks of the runs `runs` [U] alone: x [U, N, in] -> [U, N,
    out] (a run's archive under its own critic, say)."""
    *hidden, last = self.layers
    for layer in hidden:
      x = torch.relu(torch.baddbmm(layer.bias[runs], x, layer.weight[runs]))
    return torch.baddbmm(last.bias[runs], x, last.weight[runs])


def per_seed_grad_clip_(parameters, max_norm: float) -> torch.Tensor:
  """Clips each run's gradient to `max_norm` on its own; returns the norms.

  `torch.nn.utils.clip_grad_norm_` takes one norm over all parameters, which
  would couple the runs through a shared scale.
  """
  grads = [p.grad for p in parameters if p.grad is not None]
  norms = torch.sqrt(sum(g.pow(2).flatten(1).sum(1) for g in grads))
  scale = torch.clamp(max_norm / (norms + 1e-6), max=1.0)
  for g in grads:
    g.mul_(scale.view(-1, *([1] * (g.dim() - 1))))
  return norms


class RunAdam:
  """Adam over parameters with a leading run axis that steps only some runs.

  In the authors' loop (`PPOConfig.loop = 'segments'`) each run updates at
  its own times, when its own segment is full or its episode ends; a run
  that does not update must keep its parameters and its Adam moments and
  step count as they are, so that it learns as it would alone. The update
  is torch's Adam (Kingma & Ba 2015, bias-corrected moments, eps added to
  the corrected root), per run.
  """

  def __init__(self, parameters, lr: float, betas=(0.9, 0.999),
               eps: float = 1e-8):
    self.parameters = list(parameters)
    self.lr, self.betas, self.eps = lr, betas, eps
    self.exp_avg = [torch.zeros_like(p) for p in self.parameters]
    self.exp_avg_sq = [torch.zeros_like(p) for p in self.parameters]
    self.steps = torch.zeros(self.parameters[0].shape[0], dtype=torch.float64)

  def zero_grad(self):
    for p in self.parameters:
      p.grad = None

  @torch.no_grad()
  def step(self, runs: torch.Tensor):
    """One Adam step for the runs where `runs` [R] (bool) is True."""
    beta1, beta2 = self.betas
    self.steps += runs.to(self.steps.dtype)
    # Bias corrections per run; a run with no step yet never moves.
    correction1 = (1 - beta1 ** self.steps).clamp(min=1e-12)
    correction2 = (1 - beta2 ** self.steps).clamp(min=1e-12)
    for p, m, v in zip(self.parameters, self.exp_avg, self.exp_avg_sq,
                       strict=True):
      if p.grad is None:
        continue
      shape = (-1,) + (1,) * (p.dim() - 1)
      sel = runs.view(shape)
      g = p.grad
      m.copy_(torch.where(sel, beta1 * m + (1 - beta1) * g, m))
      v.copy_(torch.where(sel, beta2 * v + (1 - beta2) * g * g, v))
      c1 = correction1.to(p.dtype).view(shape)
      c2 = correction2.to(p.dtype).view(shape)
      update = self.lr / c1 * m / (v.sqrt() / c2.sqrt() + self.eps)
      p.sub_(torch.where(sel, update, torch.zeros_like(update)))

  def state_dict(self):
    return {'exp_avg': [m.clone() for m in self.exp_avg],
            'exp_avg_sq': [v.clone() for v in self.exp_avg_sq],
            'steps': self.steps.clone()}

  def load_state_dict(self, state):
    for mine, theirs in ((self.exp_avg, state['exp_avg']),
                         (self.exp_avg_sq, state['exp_avg_sq'])):
      for a, b in zip(mine, theirs, strict=True):
        a.copy_(b)
    self.steps.copy_(state['steps'])

"""Kickstarting's loss as pure functions (Schmitt et al., 2018, with a
squared-error pull on the mean, as the docs/plugins.md example has it)."""

import numpy as np
import torch


def kickstart_weight(beta, decay_updates, num_updates):
  """beta * clip(1 - n / decay_updates, 0, 1) per run: beta, linearly to 0.

  Args:
    beta: the first weight.
    decay_updates: updates until the weight reaches 0.
    num_updates: [R] each run's updates so far.
  """
  return beta * np.clip(1 - np.asarray(num_updates) / decay_updates, 0, 1)


def kickstart_loss(mean, target, mask, weight):
  """Per run: weight * mean over samples of sum_d mask (mean - target)^2.

  Args:
    mean: the target policy's mean [R, M, A] (a tensor with gradients).
    target: the source's clipped mean in target dims [R, M, A].
    mask: 1 on the dims the source drives, 0 elsewhere [R, M, A].
    weight: [R] (`kickstart_weight`).

  Returns:
    [R], the term added to each run's actor loss.
  """
  error = ((mean - target) ** 2 * mask).sum(-1)
  return torch.as_tensor(weight, dtype=torch.float32) * error.mean(-1)

"""Policy distillation's loss as a pure function.

The cross-entropy H(pi_S, pi_theta) of the source's Gaussian to the target
policy on the dims the source drives, as PTF's distillation term computes
it (`agents.ptf.learning.gaussian_cross_entropy`, reused). It differs from
KL(pi_S || pi_theta) by the source's entropy, a constant of the target's
parameters: the gradients are the same.
"""

import torch

from agents.ptf import learning as ptf_learning


def distillation_loss(src_mean, src_std, mask, mean, log_std, weight):
  """Per run: weight * mean over samples of H(pi_S(.|s), pi_theta(.|s)).

  Args:
    src_mean, src_std: the source's Gaussian in target action dims
      [R, M, A] (std 1 on the dims it does not drive).
    mask: 1 on the dims the source drives, 0 elsewhere [R, M, A].
    mean: the target policy's mean [R, M, A] (with gradients).
    log_std: its log std [R, 1, A].
    weight: the fixed distillation weight.

  Returns:
    [R], the term added to each run's actor loss.
  """
  ce = ptf_learning.gaussian_cross_entropy(src_mean, src_std, mean, log_std,
                                           mask=mask)
  return torch.as_tensor(weight, dtype=torch.float32) * ce.mean(-1)

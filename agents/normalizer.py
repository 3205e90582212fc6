"""Running mean and variance of observations, one normaliser per run."""

import numpy as np


class RunningNormalizer:
  """Per-run running mean/variance (Chan et al.'s parallel update).

  Observations are normalised as `clip((x - mean) / sqrt(var + eps), -clip,
  clip)`, as gymnasium's `NormalizeObservation` with `clip=10`.

  Attributes:
    mean: [R, D]. var: [R, D]. count: [R] (starts at 1e-4, as gymnasium's
      RunningMeanStd, so the first update is almost the batch's statistics).
  """

  def __init__(self, num_seeds, dim, clip=10.0, eps=1e-8):
    self.mean = np.zeros((num_seeds, dim))
    self.var = np.ones((num_seeds, dim))
    self.count = np.full(num_seeds, 1e-4)
    self.clip, self.eps = clip, eps

  def update(self, x, mask=None):
    """Folds in a batch x [R, N, D]; runs where `mask` [R] is False skip."""
    batch_mean = x.mean(axis=1)
    batch_var = x.var(axis=1)
    n = x.shape[1]
    total = self.count + n
    delta = batch_mean - self.mean
    new_mean = self.mean + delta * (n / total)[:, None]
    m2 = (self.var * self.count[:, None] + batch_var * n
          + delta ** 2 * (self.count * n / total)[:, None])
    new_var = m2 / total[:, None]
    keep = np.ones(len(total), bool) if mask is None else np.asarray(mask)
    self.mean = np.where(keep[:, None], new_mean, self.mean)
    self.var = np.where(keep[:, None], new_var, self.var)
    self.count = np.where(keep, total, self.count)

  def normalize(self, x, runs=None):
    """Normalises x [R, ..., D] with each run's statistics (or x [U, ...,
    D] with those of the runs `runs` [U])."""
    mean, var = self.mean, self.var
    if runs is not None:
      mean, var = mean[runs], var[runs]
    shape = (x.shape[0],) + (1,) * (x.ndim - 2) + (x.shape[-1],)
    z = (x - mean.reshape(shape)) / np.sqrt(var.reshape(shape) + self.eps)
    return np.clip(z, -self.clip, self.clip)

  def state_dict(self):
    return {'mean': self.mean.copy(), 'var': self.var.copy(),
            'count': self.count.copy()}

  def load_state_dict(self, state):
    self.mean = np.asarray(state['mean'], dtype=np.float64)
    self.var = np.asarray(state['var'], dtype=np.float64)
    self.count = np.asarray(state['count'], dtype=np.float64)

"""Running mean and variance of observations, one normaliser per run:
per dim (the MLP's), or per feature shared across links (a modular policy's)."""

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
    mean, var = self.dim_stats(runs)
    shape = (x.shape[0],) + (1,) * (x.ndim - 2) + (x.shape[-1],)
    z = (x - mean.reshape(shape)) / np.sqrt(var.reshape(shape) + self.eps)
    return np.clip(z, -self.clip, self.clip)

  def dim_stats(self, runs=None):
    """Each dim's mean and variance [R, D] (or of the runs `runs`)."""
    if runs is None:
      return self.mean, self.var
    return self.mean[runs], self.var[runs]

  def state_dict(self):
    return {'mean': self.mean.copy(), 'var': self.var.copy(),
            'count': self.count.copy()}

  def load_state_dict(self, state):
    self.mean = np.asarray(state['mean'], dtype=np.float64)
    self.var = np.asarray(state['var'], dtype=np.float64)
    self.count = np.asarray(state['count'], dtype=np.float64)


class FeatureNormalizer(RunningNormalizer):
  """Per-run running statistics per feature, shared by that feature's dims.

  A modular policy's normaliser (`agents.modular.links`): every link's
  `joint_cos` dim is one sample of the feature `joint_cos`, so the
  statistics have one entry per feature, not per dim, and the same shape
  for an arm of any length. The update is `RunningNormalizer`'s (Chan et
  al.), a batch of B observations being B * (the feature's dims) samples
  of each feature; normalised values are clipped as there.

  Attributes:
    mean: [R, F]. var: [R, F]. count: [R, F] (the prior 1e-4, as
      `RunningNormalizer`'s). dim_feature: int [D], each dim's feature.
  """

  def __init__(self, num_seeds, dim_feature, num_features=None, clip=10.0,
               eps=1e-8):
    self.dim_feature = np.asarray(dim_feature, dtype=np.int64)
    f = int(num_features or self.dim_feature.max() + 1)
    self._onehot = np.zeros((len(self.dim_feature), f))
    self._onehot[np.arange(len(self.dim_feature)), self.dim_feature] = 1.0
    self.mean = np.zeros((num_seeds, f))
    self.var = np.ones((num_seeds, f))
    self.count = np.full((num_seeds, f), 1e-4)
    self.clip, self.eps = clip, eps

  def update(self, x, mask=None):
    """Folds in a batch x [R, N, D]; runs where `mask` [R] is False skip."""
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[1] * self._onehot.sum(0)                      # [F] samples
    seen = n > 0
    safe = np.where(seen, n, 1.0)
    batch_mean = x.sum(1) @ self._onehot / safe
    dev = x - batch_mean[:, None, self.dim_feature]
    batch_var = (dev ** 2).sum(1) @ self._onehot / safe
    total = self.count + n
    delta = batch_mean - self.mean
    new_mean = self.mean + delta * n / total
    m2 = (self.var * self.count + batch_var * n
          + delta ** 2 * self.count * n / total)
    keep = np.ones(len(total), bool) if mask is None else np.asarray(mask)
    keep = keep[:, None] & seen[None]
    self.mean = np.where(keep, new_mean, self.mean)
    self.var = np.where(keep, m2 / total, self.var)
    self.count = np.where(keep, total, self.count)

  def dim_stats(self, runs=None):
    """Each dim's mean and variance [R, D]: its feature's."""
    mean, var = super().dim_stats(runs)
    return mean[:, self.dim_feature], var[:, self.dim_feature]

  def load_state_dict(self, state):
    for key in ('mean', 'var', 'count'):
      value = np.asarray(state[key], dtype=np.float64)
      if value.shape[1:] != self.mean.shape[1:]:
        raise ValueError(f'normaliser {key} has {value.shape[1:]} features; '
                         f'this one has {self.mean.shape[1:]}.')
      setattr(self, key, value)

"""Source task selection (Sec. III-B, Algorithm 2, eq. 10) and the archive."""

import numpy as np


def minmax_normalize(seq, axis=-1):
  """Scales a V-sequence to [0, 1] (eq. 10's Norm).

  A constant sequence has no shape to compare and maps to zeros instead of
  dividing by zero.
  """
  seq = np.asarray(seq, dtype=np.float64)
  lo = seq.min(axis=axis, keepdims=True)
  span = seq.max(axis=axis, keepdims=True) - lo
  return np.where(span > 0, (seq - lo) / np.where(span > 0, span, 1.0), 0.0)


def sequence_distance(source_values, target_values, axis=-1):
  """D_S = || Norm(seq_V^S) - Norm(seq_V^T) || (eq. 10), Euclidean."""
  return np.linalg.norm(minmax_normalize(source_values, axis)
                        - minmax_normalize(target_values, axis), axis=axis)


def select_source(source_values, target_values):
  """Algorithm 2, lines 3-8: the source with the smallest distance.

  Args:
    source_values: [N, R, K] V-sequences of N sources over R runs' archives.
    target_values: [R, K] the target critic's V-sequences.

  Returns:
    (selected [R] ints, distances [N, R]).
  """
  distances = sequence_distance(source_values, target_values[None])
  return distances.argmin(axis=0), distances


class RunArchive:
  """The latest K target states of each run, each filled at its own pace.

  The segments loop's archive (`PPOConfig.loop`): a run adds its states
  when it updates, which runs do at their own times.

  Attributes:
    states: [R, K, D]; run r's first `counts[r]` rows, oldest first.
    counts: [R] rows held.
  """

  def __init__(self, num_seeds, dim, capacity):
    if capacity < 1:
      raise ValueError(f'Archive size K must be >= 1, got {capacity}.')
    self.capacity = capacity
    self.states = np.zeros((num_seeds, capacity, dim))
    self.counts = np.zeros(num_seeds, dtype=np.int64)

  def add(self, run, states):
    """Appends run `run`'s states [n, D]; its earliest go beyond K."""
    kept = np.concatenate([self.states[run, :self.counts[run]], states])[
        -self.capacity:]
    self.states[run, :len(kept)] = kept
    self.counts[run] = len(kept)

  def of(self, run):
    """Run `run`'s states [n, D], oldest first."""
    return self.states[run, :self.counts[run]]

  def state_dict(self):
    """The archive's contents, for a mid-job checkpoint
    (`agents.train_state`)."""
    return {'states': self.states.copy(), 'counts': self.counts.copy()}

  def load_state_dict(self, state):
    _check_states(state['states'], self.states, self.capacity)
    self.states = np.array(state['states'], dtype=np.float64)
    self.counts = np.array(state['counts'], dtype=np.int64)


class Archive:
  """The latest K target states of every run, first in, first out (Alg. 2).

  Attributes:
    states: [R, n, D] with n <= K, oldest first.
  """

  def __init__(self, num_seeds, dim, capacity):
    if capacity < 1:
      raise ValueError(f'Archive size K must be >= 1, got {capacity}.')
    self.capacity = capacity
    self.states = np.zeros((num_seeds, 0, dim))

  def add(self, states):
    """Appends states [R, n, D]; the earliest are dropped beyond K."""
    self.states = np.concatenate([self.states, states], axis=1)[
        :, -self.capacity:]

  def state_dict(self):
    """The archive's contents, for a mid-job checkpoint
    (`agents.train_state`)."""
    return {'states': self.states.copy()}

  def load_state_dict(self, state):
    _check_states(state['states'], self.states, self.capacity)
    self.states = np.array(state['states'], dtype=np.float64)


def _check_states(states, mine, capacity):
  """Raises ValueError unless saved archive `states` [R, n, D] fit one
  whose states are `mine` [R, ., D], of capacity K (n <= K)."""
  shape, (runs, _, dim) = np.shape(states), mine.shape
  if len(shape) != 3 or (shape[0], shape[2]) != (runs, dim) or (
      shape[1] > capacity):
    raise ValueError(f'archive states of shape {shape} do not fit an archive '
                     f'of {runs} runs, {dim} dims and capacity {capacity}.')

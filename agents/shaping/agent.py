"""Reward shaping from a source critic: PPO on r + w (gamma phi(s') - phi(s)).

The classic value-transfer baseline (Brys et al., IJCAI 2015, "Policy
Transfer using Reward Shaping"), in potential-based form (Ng, Harada and
Russell, ICML 1999), which leaves the optimal policy unchanged: the
potential phi is the selected source's critic V_S on the target state,
reconstructed in the source's layout (`agents.sources.SourceModel.value`),
phi(s') = 0 at a terminal state and phi(final observation) at a time
limit (`learning.next_potentials`); where `bootstrap_truncation` is False
the time limit counts as terminal, phi(s') = 0 there too, as the critic
bootstraps nothing there. The critic learns the shaped return;
the episode returns the launcher records are the environment's.

Which source: per run, once, by eq. (10) on the first rollout, with that
rollout's discounted returns standing in for the untrained target critic
(finetune's selection), or fixed by `options.source`. Once chosen, a run's
potential never changes, which is the setting of Ng et al.'s theorem (a
potential that changed with each update would be a new shaping each
time). Selecting again against the target critic would not work here in
any case: a shaped critic learns V - w phi, not V (their Corollary 2).

The weight w defaults to 1, Ng et al.'s and Brys et al.'s plain F = gamma
phi(s') - phi(s): a textbook value, not one chosen on the gain.
"""

import dataclasses

import numpy as np

from agents import core
from agents import source_choice
from agents import sources as sources_lib
from agents.ppo import PPO
from agents.shaping import learning


@dataclasses.dataclass(frozen=True)
class ShapingOptions(source_choice.SourceOptions):
  """Shaping's settings.

  Attributes:
    weight: w of r + w (gamma phi(s') - phi(s)), >= 0 (0: PPO).
    source: a source id that every run's potential is (e.g. 'reacher2/G1');
      '' selects per run by eq. (10) on the first rollout.
    source_constants: how the source sees the target's values of the dims
      it never saw vary (`agents.sources.CONSTANT_INPUTS`, as APGT's).
  """

  weight: float = 1.0

  def __post_init__(self):
    super().__post_init__()
    if not self.weight >= 0:
      raise ValueError(f'weight must be >= 0, got {self.weight!r}.')


class Shaping(source_choice.SelectedSourceState, PPO):
  """PPO on rewards shaped by the selected source's critic."""

  # PPO's, and each run's source (the sources are frozen files).
  TRAIN_STATE = PPO.TRAIN_STATE + ('selected',)

  def __init__(self, task, seeds, config=None, sources=(), options=None):
    """Builds PPO and loads the sources.

    Args:
      task: the target task (`agents.TaskInfo`).
      seeds: one seed per run.
      config: PPO's config.
      sources: `agents.sources.SourceModel`s for this task, or
        `(source_id, checkpoint_path)` pairs.
      options: `ShapingOptions` or a mapping of its fields.

    Raises:
      ValueError: for no sources, a bad option or an unknown source id.
    """
    super().__init__(task, seeds, config)
    core.check_rollout_loop(self, 'Shaping')
    self.options = core.options_from(ShapingOptions, options)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='Shaping')
    fixed = source_choice.source_index(self.sources, self.options.source)
    # Each run's source; -1 until the first rollout chooses it.
    self.selected = np.full(self.num_seeds, -1 if fixed is None else fixed,
                            dtype=np.int64)

  def potential(self, raw_obs, run_axis=1):
    """phi: each run's selected source critic on raw target states.

    Args:
      raw_obs: target states with the run axis at `run_axis`, e.g.
        [T, R, B, D] (axis 1) or [R, B, D] (axis 0).

    Returns:
      raw_obs's shape without its last axis.
    """
    raw_obs = np.moveaxis(np.asarray(raw_obs, dtype=np.float64), run_axis, 0)
    phi = np.zeros(raw_obs.shape[:-1])
    for n, source in enumerate(self.sources):
      runs = np.flatnonzero(self.selected == n)
      if len(runs):
        phi[runs] = source.value(raw_obs[runs])
    return np.moveaxis(phi, 0, run_axis)

  def _choose(self, rollout):
    """Eq. (10) on the first rollout's states against its returns."""
    selected, _ = source_choice.select_on_returns(self.sources, rollout,
                                                  self.config.gamma)
    self.selected = np.where(self.selected < 0, selected, self.selected)

  def advantages(self, rollout):
    if (self.selected < 0).any():
      self._choose(rollout)
    phi = self.potential(rollout.raw_obs)
    phi_after = self.potential(rollout.raw_next_obs, run_axis=0)
    # NaN where no episode ended; only the truncated steps' values are read.
    phi_final = self.potential(np.nan_to_num(rollout.raw_final_obs))
    phi_next = learning.next_potentials(phi, phi_after, phi_final,
                                        rollout.terminated, rollout.truncated)
    shaped = learning.shaped_rewards(rollout.rewards, phi, phi_next,
                                     self.config.gamma, self.options.weight)
    return super().advantages(dataclasses.replace(rollout, rewards=shaped))

  def update(self):
    metrics = super().update()
    if metrics is not None:
      metrics['selection/source'] = self.selected.astype(np.float64)
    return metrics

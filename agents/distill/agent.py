"""Policy distillation: PPO plus a fixed pull toward the selected source.

A behaviour-distillation baseline (a fixed-weight policy distillation) on the
paper's PPO base: the actor loss gains weight * H(pi_S(.|s~), pi_theta(.|s))
(`learning.distillation_loss`), the cross-entropy of the selected source's
Gaussian on the reconstructed state s~ to the target policy, over the
target action dims that mean the source's actions, at a weight that never
decays. Kickstarting (`agents.kickstart`) decays its weight to 0; this is
the other end of that axis, where the source keeps its say to the end.

The source's mean is clipped to [-1, 1] (the action it would execute, as
kickstarting's target; toward an unclipped mean the policy saturated,
docs/plugins.md); its std is its own. The source is chosen per run at every
update by eq. (10) against the target critic on the rollout's states, as
kickstarting's, or fixed by `options.source`; either way every update
reports it under `selection/source`.
"""

import dataclasses

import numpy as np

from agents import core
from agents import source_choice
from agents import sources as sources_lib
from agents.distill import learning
from agents.ppo import PPO


@dataclasses.dataclass(frozen=True)
class DistillOptions(source_choice.SourceOptions):
  """Distillation's settings.

  Attributes:
    weight: the fixed weight of the distillation term, >= 0 (0: PPO). The
      default is kickstarting's first weight, so that the two differ in the
      decay (and the loss's form), not in the starting pull.
    source: a source id that every run distils from (e.g. 'reacher2/G1');
      '' selects per run at every update by eq. (10).
    source_constants: how the source sees the target's values of the dims
      it never saw vary (`agents.sources.CONSTANT_INPUTS`, as APGT's).
  """

  weight: float = 0.1

  def __post_init__(self):
    super().__post_init__()
    if not self.weight >= 0:
      raise ValueError(f'weight must be >= 0, got {self.weight!r}.')


class Distill(PPO):
  """PPO + weight * H(pi_S, pi_theta) on the source's action dims."""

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
      options: `DistillOptions` or a mapping of its fields.

    Raises:
      ValueError: for no sources, a bad option or an unknown source id.
    """
    super().__init__(task, seeds, config)
    core.check_rollout_loop(self, 'Distill')
    self.options = core.options_from(DistillOptions, options)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='Distill')
    self._fixed = source_choice.source_index(self.sources,
                                             self.options.source)
    self.selected = np.full(self.num_seeds, self._fixed or 0, dtype=int)

  def batch_extras(self, rollout):
    if self._fixed is None:
      # Per run, eq. (10) against the target critic on the rollout's states.
      states = source_choice.per_run(rollout.raw_obs)
      self.selected, _ = source_choice.select(self.sources, states,
                                              self.value(states))
    mean, std, mask = source_choice.source_actions(
        self.sources, self.selected, rollout.raw_obs, self.task.act_dim)
    return {'src_mean': mean, 'src_std': std, 'src_mask': mask}

  def extra_actor_loss(self, mb):
    return learning.distillation_loss(
        mb['src_mean'], mb['src_std'], mb['src_mask'], mb['mean'],
        mb['log_std'], self.options.weight)

  def update(self):
    metrics = super().update()
    if metrics is not None:
      metrics['selection/source'] = self.selected.astype(np.float64)
    return metrics

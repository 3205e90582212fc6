"""Kickstarting (Schmitt et al., 2018): PPO pulled toward a source's policy.

The registered form of the plug-in example of docs/plugins.md (which stays
there as the tutorial), with its defaults: at every update, per run, the
source whose critic's V-sequence over the rollout's states is nearest the
target's (the paper's eq. 10) is selected, and the actor loss gains
w * || mean(s) - clip(mean_S(s), -1, 1) ||^2 on the target action dims that
mean the source's actions, with w = beta (1 - n / decay_updates) after n
updates, and 0 from `decay_updates` on (`learning.kickstart_weight`). The
clip: the action the source would execute; toward its unclipped mean the
policy saturated (docs/plugins.md). The sources see the dims they never saw
vary by `options.source_constants`, as every agent that reads sources.

The target's V-sequence: from update 1 on, the target critic's, as in the
example. At a run's update 0 the critic is an untrained network, and that
is the update where the pull is strongest (w = beta), so there it is the
rollout's own discounted returns instead (`source_choice.rollout_returns`,
as finetune's one-time selection). Measured on 12 runs of the first
rollout (8 x 128 steps) of reacher3/g, where reacher2/G1 is the source of
the target's goal: the fresh critic picks G1 in 1 run (paper protocol) and
2 (gae), no better than chance (3 of 12), the returns in 12 and 12; on
reacher3/g_prime the returns pick G1 or G4 (the two nearest goals) in
every run (12 and 12), the fresh critic in 7 and 7. So the registered
agent is the example from update 1 on, and differs from it in update 0's
selection alone.
"""

import dataclasses

import numpy as np

from agents import core
from agents import source_choice
from agents import sources as sources_lib
from agents.kickstart import learning
from agents.ppo import PPO
from hetero_suite import checks


@dataclasses.dataclass(frozen=True)
class KickstartOptions:
  """Kickstarting's settings (the docs/plugins.md example's defaults).

  Attributes:
    beta: the first weight of the pull toward the source, >= 0.
    decay_updates: updates until the weight reaches 0 (linearly), >= 1.
    source_constants: how the sources see the target's values of the dims
      they never saw vary (`agents.sources.CONSTANT_INPUTS`, as APGT's), in
      the selection and in the pull.
  """

  beta: float = 0.1
  decay_updates: int = 10
  source_constants: str = sources_lib.DEFAULT_CONSTANT_INPUTS

  def __post_init__(self):
    if not self.beta >= 0:
      raise ValueError(f'beta must be >= 0, got {self.beta!r}.')
    checks.check_integer('decay_updates', self.decay_updates)
    sources_lib.check_constant_inputs(self.source_constants)


class Kickstart(PPO):
  """PPO + w * || mean(s) - mean_S(s) ||^2 on the source's action dims."""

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
      options: `KickstartOptions` or a mapping of its fields.

    Raises:
      ValueError: for no sources or a bad option (a `source_constants` not
        in `agents.sources.CONSTANT_INPUTS`, naming them).
    """
    super().__init__(task, seeds, config)
    core.check_rollout_loop(self, 'Kickstart')
    self.options = core.options_from(KickstartOptions, options)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='Kickstart')
    self.selected = np.zeros(self.num_seeds, dtype=int)

  def batch_extras(self, rollout):
    # Per run, eq. (10) on this rollout's states, against the target critic,
    # or at the run's first update its returns (see the module docstring).
    states = source_choice.per_run(rollout.raw_obs)
    values = self.value(states)
    first = self.num_updates == 0
    if first.any():
      returns = source_choice.per_run(source_choice.rollout_returns(
          rollout.rewards, rollout.terminated, rollout.truncated,
          self.config.gamma))
      values = np.where(first[:, None], returns, values)
    self.selected, _ = source_choice.select(self.sources, states, values)
    target, _, mask = source_choice.source_actions(
        self.sources, self.selected, rollout.raw_obs, self.task.act_dim)
    return {'kick_target': target, 'kick_mask': mask}

  def extra_actor_loss(self, mb):
    o = self.options
    weight = learning.kickstart_weight(o.beta, o.decay_updates,
                                       self.num_updates)
    return learning.kickstart_loss(mb['mean'], mb['kick_target'],
                                   mb['kick_mask'], weight)

  def update(self):
    metrics = super().update()
    if metrics is not None:
      metrics['selection/source'] = self.selected.astype(float)
    return metrics

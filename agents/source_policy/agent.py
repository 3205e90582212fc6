"""The zero-shot floor: act with the selected source's policy, learn nothing.

Each run acts with one source's mean action, clipped to [-1, 1], on the
target action dims that mean the source's actions (`action_index`), and 0
on the target's other action dims; it never learns. What it scores is what
the sources alone are worth on the target, the floor a transfer method
should rise above.

The policy is built as fine-tuning builds its start (`agents.finetune.
surgery`): the source's actor rebuilt in the target's dims, whose mean is
the source's mean on the mapped dims and exactly 0 on the others, applied
through the transplanted normaliser. So the agent is a PPO that never
updates, and its checkpoints restore into a PPO (`agents.evaluate.
load_policy`) that acts as it does.

The source: `options.source`, or per run by eq. (10) on the first rollout
as `agents.finetune` chooses (against the rollout's discounted returns,
for the reason given there). That first rollout is acted by the fresh
policy (PPO's initial Gaussian, mean near 0 and std 1) and costs one
rollout of the budget; from then on the source acts, deterministically.
Every `rollout_length` steps `update()` learns nothing and returns
`selection/source`, so that reports show the source of every run as they
do for the other transfer agents.
"""

import dataclasses

import numpy as np

from agents import core
from agents import source_choice
from agents import sources as sources_lib
from agents.finetune import normalizer as normalizer_lib
from agents.finetune import surgery
from agents.ppo import PPO


@dataclasses.dataclass(frozen=True)
class SourcePolicyOptions(source_choice.SourceOptions):
  """The zero-shot agent's settings.

  Attributes:
    source: the id of the source every run acts with (e.g. 'reacher2/G1');
      '' chooses per run by eq. (10) on the first rollout.
    source_constants: how the source sees the target's values of the dims
      it never saw vary (`agents.sources.CONSTANT_INPUTS`, as APGT's).
  """


class SourcePolicy(source_choice.SelectedSourceState, PPO):
  """A source's clipped mean action in the target's dims; no learning."""

  # PPO's (its first rollout), each run's source and the steps counted.
  TRAIN_STATE = PPO.TRAIN_STATE + ('selected', '_steps')

  def __init__(self, task, seeds, config=None, sources=(), options=None):
    """Builds the (never updated) PPO and loads the sources.

    Args:
      task: the target task (`agents.TaskInfo`).
      seeds: one seed per run.
      config: PPO's config (its sizes must be the sources').
      sources: `agents.sources.SourceModel`s for this task, or
        `(source_id, checkpoint_path)` pairs.
      options: `SourcePolicyOptions` or a mapping of its fields.

    Raises:
      ValueError: for no sources, a bad option, an unknown source id, or a
        source whose networks do not fit the target's.
    """
    super().__init__(task, seeds, config)
    core.check_rollout_loop(self, 'SourcePolicy')
    self.options = core.options_from(SourcePolicyOptions, options)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='SourcePolicy')
    for source in self.sources:
      surgery.check_compatible(source, self.config, 'SourcePolicy')
    # The normaliser the surgery makes of PPO's (`surgery.transplant`),
    # from the start, as Finetune's: with no dim fixed it computes what
    # PPO's does, and a fresh agent then restores a mid-job state of one
    # that has chosen (`load_train_state`) into the same kind of object.
    self.obs_norm = normalizer_lib.carried(self.obs_norm)
    self.selected = np.full(self.num_seeds, -1, dtype=np.int64)
    self._steps = 0  # Steps since the last update() that returned metrics.
    fixed = source_choice.source_index(self.sources, self.options.source)
    if fixed is not None:
      self._transplant(np.full(self.num_seeds, fixed))

  @property
  def chosen(self) -> bool:
    """Whether every run acts with its source."""
    return bool((self.selected >= 0).all())

  def _transplant(self, selected):
    for n, source in enumerate(self.sources):
      surgery.transplant(self, source,
                         np.flatnonzero((selected == n) & ~self.frozen))
    self.selected = np.asarray(selected, dtype=np.int64).copy()

  def act(self, obs, deterministic=False):
    """The source's clipped mean (the fresh policy's sample until chosen)."""
    if not self.chosen:
      return super().act(obs, deterministic)
    mean, _ = self.policy(self.check_obs(obs))  # No normaliser update.
    return np.clip(mean.double().numpy(), -1.0, 1.0)

  def observe(self, transition):
    if not self.chosen:
      super().observe(transition)  # The first rollout, for the selection.
    else:
      self._steps += 1

  def update(self):
    """Learns nothing; every `rollout_length` steps, the selection."""
    cfg = self.config
    if not self.chosen:
      if self.rollout_step < cfg.rollout_length:
        return None
      rollout = self.rollout()
      selected, distances = source_choice.select_on_returns(
          self.sources, rollout, cfg.gamma)
      self._transplant(selected)
      metrics = {f'selection/distance/{s.source_id}': d
                 for s, d in zip(self.sources, distances, strict=True)}
    elif self._steps < cfg.rollout_length:
      return None
    else:
      metrics = {}
    self._steps = 0
    # A pass of collection counts as PPO's update would (the 'updates'
    # budget), though nothing is learned.
    self.num_updates += ~self.frozen
    metrics['selection/source'] = self.selected.astype(np.float64)
    return metrics

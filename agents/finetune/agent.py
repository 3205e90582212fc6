"""Fine-tuning: the target's networks start from one source, then plain PPO.

Per run, one source model's actor, critic, log std and observation
statistics are rebuilt in the target's dims by weight surgery through the
correspondence (`agents.finetune.surgery`), and PPO learns from there,
unchanged but for the normaliser: on the dims the source carries its
statistics are held as the source's until the run's first gradient step
(`agents.finetune.normalizer`), then run on from there, at the source's
count, as in the source's own further training.

Why held at first: the running update, started from the source's
statistics, moves them toward the target's. On a dim the source never saw
vary (a fixed goal) the source's variance is about 2e-9, so on a target
whose goal is not the source's (every g' target) the goal's normalised
input shrinks from the +-10 clip as about 1/sqrt(t), and the policy with
it: measured on reacher3/g_prime from reacher2/G1 under the default rule
'clip', with the statistics running, act() alone (no gradient step) moved
the policy mean 0.57 from the source's by the end of one rollout of 8 x
128 steps and 1.55 by the end of ten (the goal's input from -10 to -6.7
and -2.1; with the paper protocol's G1, 0.74 and 2.31). Held, the first
rollout is the source's policy.

Why released: held for good, the goal's input stays at the clip, where the
source's network is outside its data, and the target does not learn on g'
(final success 0.001-0.12 on the four g' targets of the paper tier, against
0.58-0.95 running; `agents.finetune.normalizer`). Released, the drift above
resumes after the first rollout: it is what moves the goal's input off the
clip. The other design, the source-input rule as a fixed transform before
a normaliser that starts fresh, would standardise the transformed inputs by
the target's own statistics from the first batch on (the clipped goal
input, constant on a fixed goal, would become 0), so the first rollout
would not be the source's policy.

When the surgery happens:
- with `options.source` (a source id), at construction: every run starts
  from that source, and the first rollout is already the source's policy
  (its mean action is `SourceModel.policy`'s on the same target states, on
  every step until the first gradient step, a g' goal included; tested to
  1e-3 over ten rollouts of act() in tests/test_baselines_agents.py);
- otherwise the source is chosen per run by the paper's eq. (10), which
  needs target states. An agent cannot step the env itself, so the first
  rollout is collected by the fresh networks; at the first update the
  selection is made on that rollout's states, and the selected source is
  transplanted into the run. That first update is PPO's as usual (on the
  fresh networks), and the surgery then overwrites every parameter it
  touched, the normaliser's statistics, and Adam's moments (cleared): the
  first rollout, collected by another policy than the transplanted one,
  teaches the transplanted networks nothing (learning from it would be
  off-policy: its log-probabilities and values are the fresh networks').
  It costs one rollout of the budget (8 x 128 steps, about 10 of 1000
  episodes), spent as PPO spends its first.

Eq. (10) compares the sources' V-sequences with the target's. Before its
first update the target's critic is an untrained network, so the target's
V-sequence is taken from the first rollout's own discounted returns
(`source_choice.rollout_returns`, a Monte Carlo estimate of V_T of the
behaviour policy) instead. Measured on 12 runs of the first rollout (8 x
128 steps), paper protocol: the returns pick reacher2/G1 (the source of the
target's goal) on reacher3/g in 10 runs, the fresh critic in none; on
reacher3/g_prime G4 in 7 and 1 (gae protocol: 8 and 0 on g, 5 and 2 on
g'). The choice is made once and kept: every update reports it under
`selection/source`, as APGT reports its own.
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
class FinetuneOptions(source_choice.SourceOptions):
  """Fine-tuning's settings.

  Attributes:
    source: the id of the source every run starts from (e.g.
      'reacher2/G1'); '' chooses per run by eq. (10) on the first rollout.
    source_constants: how the transplanted networks see the dims the source
      never saw vary (`agents.sources.CONSTANT_INPUTS`, as APGT's): 'mean'
      (not at all: their rows start at 0), 'clip' (through the source's
      statistics, as trained) or 'centre' (minus its mean, unscaled).
  """


class Finetune(source_choice.SelectedSourceState, PPO):
  """PPO whose runs start from a source's networks, rebuilt by surgery."""

  # PPO's, and each run's source (the sources are frozen files).
  TRAIN_STATE = PPO.TRAIN_STATE + ('selected',)

  def __init__(self, task, seeds, config=None, sources=(), options=None):
    """Builds PPO, loads the sources and, with a fixed source, transplants it.

    Args:
      task: the target task (`agents.TaskInfo`).
      seeds: one seed per run.
      config: PPO's config.
      sources: `agents.sources.SourceModel`s for this task, or
        `(source_id, checkpoint_path)` pairs.
      options: `FinetuneOptions` or a mapping of its fields.

    Raises:
      ValueError: for no sources, a bad option, an unknown source id, or a
        source whose networks do not fit the target's (sizes, head,
        normalisation).
    """
    super().__init__(task, seeds, config)
    core.check_rollout_loop(self, 'Finetune')
    # PPO's normaliser, able to hold the dims the surgery carries; until
    # the surgery it holds none and computes what PPO's does.
    self.obs_norm = normalizer_lib.CarriedNormalizer(
        self.num_seeds, task.obs_dim, self.obs_norm.clip, self.obs_norm.eps)
    self.options = core.options_from(FinetuneOptions, options)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='Finetune')
    for source in self.sources:  # Refused now, not at the first update.
      surgery.check_compatible(source, self.config, 'Finetune')
    fixed = source_choice.source_index(self.sources, self.options.source)
    # Each run's source; -1 until chosen.
    self.selected = np.full(self.num_seeds, -1, dtype=np.int64)
    if fixed is not None:
      self._transplant(np.full(self.num_seeds, fixed))

  @property
  def source_ids(self):
    return [s.source_id for s in self.sources]

  @property
  def chosen(self) -> bool:
    """Whether every run has its source (after the surgery)."""
    return bool((self.selected >= 0).all())

  def _transplant(self, selected):
    """The surgery for every run that is not frozen (a frozen run keeps its
    model: it has its budget and learns no more)."""
    for n, source in enumerate(self.sources):
      surgery.transplant(self, source,
                         np.flatnonzero((selected == n) & ~self.frozen))
    self.selected = np.asarray(selected, dtype=np.int64).copy()

  def update(self):
    if self.chosen:
      metrics = super().update()
      if metrics is not None:
        # The first gradient step on the transplanted networks is taken:
        # the carried statistics run from now on (the module docstring).
        self.obs_norm.release()
    else:
      if self.rollout_step < self.config.rollout_length:
        return None
      rollout = self.rollout()
      selected, distances = source_choice.select_on_returns(
          self.sources, rollout, self.config.gamma)
      metrics = super().update()  # Overwritten below: see the docstring.
      self._transplant(selected)
      # Adam's moments belong to the fresh networks' gradients.
      self.optimizer.state.clear()
      for sid, d in zip(self.source_ids, distances, strict=True):
        metrics[f'selection/distance/{sid}'] = d
    if metrics is not None:
      metrics['selection/source'] = self.selected.astype(np.float64)
    return metrics

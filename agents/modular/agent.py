"""The modular family's methods: a pretrained modular network, zero-shot
or fine-tuned by PPO.

- `ModularFinetune` (`modular_finetune_smp`, `modular_finetune_transformer`):
  PPO with the architecture, every run starting from the pretrained
  network (`pretrain.load_into`: weights, the shared log std, and the
  per-feature normaliser's statistics, which then run on at their
  pretraining count, as finetune's do at the source's), at the tier's
  budget.
- `ModularCritic` (`modular_critic_smp`, `modular_critic_transformer`):
  PPO whose actor and log std start afresh (PPO's own initialisation for
  the run's seed) over the pretrained critic and normaliser. Chosen on one
  target: the reacher4/g diagnostic
  (`baselines/diagnostics/paper/modular_finetune_parts/`) found that the
  distilled policy costs `modular_finetune_smp` its start while the
  distilled critic costs nothing and the distilled normaliser is needed.
- `ModularZeroShot` (`modular_zeroshot_smp`, ...): the pretrained network
  acting with its mean, clipped to [-1, 1], learning nothing: a floor, as
  `source_policy` is for the fixed-size sources.

The pretrained model is the shipped one whose training sources are the
experiment's own (`pretrain.find_pretrained`: the same tasks and model
files), or the file `options.pretrained` names. PPO from scratch with the
architecture is `ppo_smp` / `ppo_transformer` (`PPOConfig.architecture`),
which separates the architecture from the transfer.
"""

import dataclasses

import numpy as np

from agents import core
from agents import sources as sources_lib
from agents.modular import pretrain
from agents.ppo import PPO
from agents.ppo import PPOConfig

MODULAR_ARCHITECTURES = ('smp', 'transformer')


@dataclasses.dataclass(frozen=True)
class ModularOptions:
  """The modular methods' settings.

  Attributes:
    pretrained: a pretrained model file (`python -m launch.pretrain`); ''
      the shipped one trained on the experiment's sources.
  """

  pretrained: str = ''

  def __post_init__(self):
    if not isinstance(self.pretrained, str):
      raise ValueError(f"pretrained must be a file path or '', got "
                       f'{self.pretrained!r}.')


def _config(config, architecture):
  if architecture not in MODULAR_ARCHITECTURES:
    raise ValueError(f'architecture must be one of '
                     f'{", ".join(MODULAR_ARCHITECTURES)}, got '
                     f'{architecture!r}.')
  return PPOConfig.from_any(config, architecture=architecture)


class ModularFinetune(PPO):
  """PPO from a pretrained modular network (the parts `PARTS` of it)."""

  PARTS = pretrain.PARTS

  def __init__(self, task, seeds, config=None, sources=(), options=None,
               architecture='smp', pretrained_dir=''):
    """Builds PPO with `architecture` and loads the pretrained model.

    Args:
      task: the target task (`agents.TaskInfo`).
      seeds: one seed per run.
      config: PPO's config (its `architecture` is replaced).
      sources: the experiment's `SourceModel`s (or (id, path) pairs): which
        pretrained model is the experiment's.
      options: `ModularOptions` or a mapping of its fields.
      architecture: 'smp' or 'transformer'.
      pretrained_dir: where the experiment's pretrained model is looked for
        when `options.pretrained` names none (a directory with
        `models.json`; the launcher passes the shipped `baselines/modular/`).

    Raises:
      ValueError: one line, for a task without links, no pretrained model
        for these sources, or one that does not fit.
    """
    super().__init__(task, seeds, _config(config, architecture))
    core.check_rollout_loop(self, type(self).__name__)
    self.options = core.options_from(ModularOptions, options)
    path = self.options.pretrained
    if not path:
      models = sources_lib.load_sources(sources, task,
                                        agent=type(self).__name__)
      path = pretrain.find_pretrained(architecture, models, pretrained_dir)
    self.pretrained_path = path
    # Hashed as it is read, for the run's record (launch/sweep/jobs.py).
    self.pretrained_sha256 = sources_lib.file_sha256(path)
    self.pretrained = pretrain.load_model(path)
    pretrain.load_into(self, self.pretrained, path, self.PARTS)


class ModularCritic(ModularFinetune):
  """PPO with a fresh actor and log std over the pretrained critic and
  normaliser."""

  PARTS = ('critic', 'obs_norm')


class ModularZeroShot(ModularFinetune):
  """The pretrained network's clipped mean action; it never learns."""

  # PPO's (the pretrained model is reloaded from its file), and the steps
  # counted toward the next (empty) update.
  TRAIN_STATE = ModularFinetune.TRAIN_STATE + ('_steps',)

  def __init__(self, *args, **kwargs):
    super().__init__(*args, **kwargs)
    self._steps = 0

  def act(self, obs, deterministic=False):
    del deterministic  # Always the mean.
    mean, _ = self.policy(self.check_obs(obs))  # No normaliser update.
    return np.clip(mean.double().numpy(), -1.0, 1.0)

  def observe(self, transition):
    del transition
    self._steps += 1

  def update(self):
    """Learns nothing; every `rollout_length` steps an empty update, so
    that the 'updates' budget counts as it does for PPO."""
    if self._steps < self.config.rollout_length:
      return None
    self._steps = 0
    self.num_updates += ~self.frozen
    return {}

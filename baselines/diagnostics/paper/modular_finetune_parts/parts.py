"""Which part of the distilled start costs `modular_finetune_smp` on the
paper tier: a diagnostic plug-in (docs/plugins.md), not a method.

Each class starts every run as `modular_finetune_smp` does (the distilled
SMP of `baselines/modular/paper_smp.pt`: actor, shared log std, critic and
per-feature normaliser), then puts one part back to what `ppo_smp` starts
with for the same seed (a fresh `PPO` built with the same seeds and config,
so the reset part is bit for bit `ppo_smp`'s initialisation):

- `ResetStd`: the log std back to `init_log_std` (0; the distilled one is
  -0.48);
- `ResetActor`: the actor and the log std (the policy learns from scratch
  against the distilled critic and normaliser);
- `ResetCritic`: the critic (the distilled policy, a critic from scratch);
- `ResetNorm`: the normaliser's statistics (count 0).

Run from this folder (README.md has the commands and the results).
"""

import torch

from agents.modular.agent import ModularFinetune
from agents.ppo import PPO


class _Reset(ModularFinetune):
  """`modular_finetune_smp` with the parts `PARTS` at PPO's own start."""

  PARTS = ()

  def __init__(self, task, seeds, config=None, sources=(), options=None):
    super().__init__(task, seeds, config, sources, options,
                     architecture='smp')
    fresh = PPO(task, seeds, self.config)
    with torch.no_grad():  # In place: the optimizer holds these tensors.
      if 'actor' in self.PARTS:
        self.actor.load_state_dict(fresh.actor.state_dict())
      if 'log_std' in self.PARTS:
        self.log_std.copy_(fresh.log_std)
      if 'critic' in self.PARTS:
        self.critic.load_state_dict(fresh.critic.state_dict())
    if 'obs_norm' in self.PARTS:
      self.obs_norm.load_state_dict(fresh.obs_norm.state_dict())


class ResetStd(_Reset):
  PARTS = ('log_std',)


class ResetActor(_Reset):
  PARTS = ('actor', 'log_std')


class ResetCritic(_Reset):
  PARTS = ('critic',)


class ResetNorm(_Reset):
  PARTS = ('obs_norm',)

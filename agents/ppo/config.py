"""PPO's configuration (Table II of the paper, and CleanRL's defaults)."""

import dataclasses
from typing import Any, Mapping

from hetero_suite import checks


LOOPS = ('rollout', 'segments')
POLICY_HEADS = ('gaussian', 'tanh_softplus')


@dataclasses.dataclass(frozen=True)
class PPOConfig:
  """Hyperparameters of PPO, shared by every method built on it.

  Attributes:
    num_envs: environments per run (seed).
    rollout_length: control steps per env between updates; an update learns
      from num_envs * rollout_length transitions per run.
    gamma: discount (Table II: 0.99).
    gae_lambda: GAE's lambda (not in the paper; CleanRL's 0.95).
    learning_rate: Adam's step size (Table II: 1e-3).
    adam_eps: Adam's epsilon (CleanRL: 1e-5).
    update_epochs: passes over each rollout.
    num_minibatches: minibatches per pass.
    clip_coef: PPO's ratio clip.
    vf_coef: weight of the critic's loss.
    ent_coef: weight of the entropy bonus.
    max_grad_norm: per-run gradient norm clip; 0: none (the authors').
    hidden: hidden units per layer (Table II: 64).
    num_layers: linear layers per network (Table II: 3).
    init_log_std: initial log standard deviation of the policy.
    norm_obs: normalise observations with running statistics.
    norm_adv: standardise advantages per minibatch.
    bootstrap_truncation: bootstrap a time-limit end from V of the final
      observation (True), or count the time limit as terminal (False; one
      reading of the paper's "the RL process ... will terminate when its
      moving steps exceed a fixed number").
    loop: when a run learns and from what. 'rollout' (CleanRL's): every
      `rollout_length` steps of its `num_envs` envs, `update_epochs` passes
      of `num_minibatches` minibatches. 'segments' (the PTF authors'
      `run/run_ppo.py`, which the paper's comparison runs on): each run
      updates on its own segment, which ends after `rollout_length` steps
      (the authors' `batch_size`, the paper's M) or at its episode's end,
      whichever comes first, with one gradient step; one env per run, runs
      updating at their own times (`networks.RunAdam`).
    policy_head: 'gaussian' (a mean from the network and a state-
      independent log std, CleanRL's) or 'tanh_softplus' (the authors':
      mean tanh(.) and std softplus(.) + 1e-9, both from the network).
    architecture: the actor's and critic's networks (`agents.architectures`):
      'mlp' (Table II's), 'smp' or 'transformer' (modular, over the arm's
      links), or an import path 'my_pkg.my_module:MyArchitecture'.
  """

  num_envs: int = 8
  rollout_length: int = 128
  gamma: float = 0.99
  gae_lambda: float = 0.95
  learning_rate: float = 1e-3
  adam_eps: float = 1e-5
  update_epochs: int = 10
  num_minibatches: int = 4
  clip_coef: float = 0.2
  vf_coef: float = 0.5
  ent_coef: float = 0.0
  max_grad_norm: float = 0.5
  hidden: int = 64
  num_layers: int = 3
  init_log_std: float = 0.0
  norm_obs: bool = True
  norm_adv: bool = True
  bootstrap_truncation: bool = True
  loop: str = 'rollout'
  policy_head: str = 'gaussian'
  architecture: str = 'mlp'

  def __post_init__(self):
    for name in ('num_envs', 'rollout_length', 'update_epochs',
                 'num_minibatches', 'hidden', 'num_layers'):
      checks.check_integer(f'PPOConfig.{name}', getattr(self, name))
    if self.num_layers < 2:
      raise ValueError(f'PPOConfig.num_layers must be >= 2, got '
                       f'{self.num_layers}.')
    if (self.num_envs * self.rollout_length) % self.num_minibatches:
      raise ValueError(
          f'num_envs * rollout_length ({self.num_envs * self.rollout_length})'
          f' must divide into num_minibatches ({self.num_minibatches}).')
    if not 0 < self.gamma <= 1 or not 0 <= self.gae_lambda <= 1:
      raise ValueError(f'gamma must be in (0, 1] and gae_lambda in [0, 1], '
                       f'got {self.gamma}, {self.gae_lambda}.')
    if self.learning_rate <= 0 or self.clip_coef <= 0:
      raise ValueError('learning_rate and clip_coef must be positive, got '
                       f'{self.learning_rate}, {self.clip_coef}.')
    for name, valid in (('loop', LOOPS), ('policy_head', POLICY_HEADS)):
      if getattr(self, name) not in valid:
        raise ValueError(f'PPOConfig.{name} must be one of '
                         f'{", ".join(valid)}, got {getattr(self, name)!r}.')
    from agents import architectures  # pylint: disable=import-outside-toplevel
    architectures.check_name(self.architecture)
    if self.max_grad_norm < 0:
      raise ValueError(f'PPOConfig.max_grad_norm must be >= 0 (0: no clip), '
                       f'got {self.max_grad_norm}.')
    if self.loop == 'segments':
      # The authors' loop: one env per run and one step per segment.
      for name in ('num_envs', 'update_epochs', 'num_minibatches'):
        if getattr(self, name) != 1:
          raise ValueError(f"PPOConfig.{name} must be 1 with loop "
                           f"'segments' (one env per run, one gradient step "
                           f'per segment), got {getattr(self, name)}.')

  @classmethod
  def from_any(cls, config: Any = None, **overrides) -> 'PPOConfig':
    """From None, a PPOConfig, or a mapping (a dict or ConfigDict).

    Raises:
      ValueError: for a key that is not a field, naming the valid ones.
    """
    from agents import core  # pylint: disable=import-outside-toplevel
    return core.options_from(cls, config, **overrides)

  def to_dict(self) -> Mapping[str, Any]:
    return dataclasses.asdict(self)

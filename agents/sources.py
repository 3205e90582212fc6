"""Source models for transfer: a trained checkpoint seen from a target task.

A `SourceModel` loads a one-run PPO checkpoint (e.g. `baselines/sources/
reacher2_G1.pt`) and evaluates its critic and policy on *target* states,
reconstructed in the source's layout by `hetero_suite.correspondence` (the
paper's state-vector reconstruction, Sec. III-B) and normalised with the
source's own observation normaliser, so the source sees states the way it
was trained.
"""

import numpy as np
import torch

from agents import checkpoint
from agents import networks
from agents.normalizer import RunningNormalizer
from hetero_suite import specs


class SourceModel:
  """A frozen source critic and policy, applied to target states.

  Attributes:
    source_id: e.g. `reacher2/G1`.
    state_index: int [D_S]; `target_obs[..., state_index]` is the state in
      the source's layout.
    action_index: int [A_S]; target action dims of the source's actions.
  """

  def __init__(self, source_id, path, target_state_names, target_action_names,
               state_mapping=None):
    """Loads `path` and builds the correspondence to the target.

    Raises:
      ValueError: naming the file if it is not a one-run checkpoint, or
        naming the source dims that the target lacks.
    """
    payload = checkpoint.load(path)
    if len(payload['seeds']) != 1:
      raise ValueError(f'Source model {path!r} holds '
                       f'{len(payload["seeds"])} runs; save one run '
                       '(agent.save(path, seed_indices=[k])).')
    self.source_id = source_id
    self.path = path
    self.state_names = tuple(payload['state_names'])
    self.action_names = tuple(payload['action_names'])
    try:
      self.state_index = specs.correspondence(
          specs.StateSpec(self.state_names),
          specs.StateSpec(tuple(target_state_names)), state_mapping)
      self.action_index = specs.correspondence(
          specs.StateSpec(self.action_names),
          specs.StateSpec(tuple(target_action_names)))
    except ValueError as err:
      raise ValueError(f'Source {source_id} ({path}) does not fit the '
                       f'target: {err}') from None
    cfg = payload['config']
    state = payload['state']
    generator = [torch.Generator().manual_seed(0)]
    obs_dim, act_dim = len(self.state_names), len(self.action_names)
    self.critic = networks.BatchedMLP(generator, obs_dim, 1, cfg['hidden'],
                                      cfg['num_layers'])
    self.actor = networks.BatchedMLP(generator, obs_dim, act_dim,
                                     cfg['hidden'], cfg['num_layers'])
    self.critic.load_state_dict(state['critic'])
    self.actor.load_state_dict(state['actor'])
    self.log_std = state['log_std'].clone()
    for p in list(self.critic.parameters()) + list(self.actor.parameters()):
      p.requires_grad_(False)
    self._norm = cfg.get('norm_obs', True)
    self.obs_norm = RunningNormalizer(1, obs_dim)
    self.obs_norm.load_state_dict(
        {k: v[:1].numpy() for k, v in state['obs_norm'].items()})

  def _inputs(self, target_obs):
    x = np.asarray(target_obs, dtype=np.float64)[..., self.state_index]
    if self._norm:
      x = self.obs_norm.normalize(x[None])[0]  # The source's own statistics.
    shape = x.shape
    return torch.as_tensor(x.reshape(1, -1, shape[-1]),
                           dtype=torch.float32), shape[:-1]

  def value(self, target_obs) -> np.ndarray:
    """V_S of target states [..., D_T] -> [...]."""
    z, lead = self._inputs(target_obs)
    with torch.no_grad():
      return self.critic(z).double().numpy().reshape(lead)

  def policy(self, target_obs):
    """Mean [..., A_S] and std [A_S] of the source policy on target states."""
    z, lead = self._inputs(target_obs)
    with torch.no_grad():
      mean = self.actor(z).double().numpy().reshape(lead + (-1,))
    return mean, np.exp(self.log_std.double().numpy().reshape(-1))

"""Source models for transfer: a trained checkpoint seen from a target task.

A `SourceModel` loads a one-run PPO checkpoint (e.g. `baselines/sources/
reacher2_G1.pt`) and evaluates its critic and policy on *target* states,
reconstructed in the source's layout by `hetero_suite.correspondence` (the
paper's state-vector reconstruction, Sec. III-B) and normalised with the
source's own observation normaliser, so the source sees states the way it
was trained.
"""

import copy
import hashlib

import numpy as np
import torch

from agents import checkpoint
from agents import networks
from agents.normalizer import RunningNormalizer
from hetero_suite import specs

# A source dim whose running variance stayed below this never varied in the
# source's training: the goal dims of a source trained on one fixed goal end
# at about 2e-9, the residue of the normaliser's prior (var 1 at count 1e-4).
CONSTANT_VAR = 1e-6
# How a source sees target values of the dims it never saw vary:
# - 'mean': at the value it saw (0 after normalisation), so it
#   evaluates the target state as if the goal were its own, while the
#   relative dims (the fingertip-to-goal vector) still carry the target's
#   goal;
# - 'clip' (the default, `DEFAULT_CONSTANT_INPUTS`): through its own
#   normaliser, as trained; any value but the one it
#   saw lands on the +-10 clip (a g' target's goal seen by a G1 source), so
#   V_S there is the critic far outside its data. How the two compare is
#   measured in docs/results.md;
# - 'centre': centred on the source's running mean but neither divided by
#   its (near-zero) std nor clipped, i.e. in raw units, as a source trained
#   without observation normalisation would see them: another goal enters
#   as its offset from the source's goal in metres (g' seen by a G1 source:
#   -0.06 and -0.13), near the source's data rather than at +-10.
# Every other dim is normalised and clipped as trained under every rule (and
# a source trained without normalisation sees raw dims under every rule).
# How each ranks target states against the target's own critic is measured
# by `python -m launch.sources_quality` (docs/agents.md).
CONSTANT_INPUTS = ('clip', 'mean', 'centre')
# The default rule of every agent that reads sources, decided by the
# selection criterion written in configs/base.py (`python -m
# launch.input_rules`; docs/results.md).
DEFAULT_CONSTANT_INPUTS = 'clip'


def check_constant_inputs(mode, name='source_constants'):
  """Raises ValueError unless `mode` is one of `CONSTANT_INPUTS`."""
  if mode not in CONSTANT_INPUTS:
    raise ValueError(f'{name} must be one of {", ".join(CONSTANT_INPUTS)}, '
                     f'got {mode!r}.')


class SourceModel:
  """A frozen source critic and policy, applied to target states.

  What a transfer agent gets of a source (the launcher hands one per entry
  of `config.sources` to every agent whose factory takes `sources`):

  Attributes:
    source_id: e.g. `reacher2/G1`.
    path: the checkpoint file.
    sha256: the checkpoint's SHA-256 (hex), as the launcher records it.
    state_names: the source's own state dims, e.g. `joint_cos/0`.
    action_names: the source's own action dims, e.g. `motor/0`.
    state_index: int [D_S]; `target_obs[..., state_index]` is the state in
      the source's layout (`state_names` order).
    action_index: int [A_S]; `target_action[..., action_index]` are the
      target action dims that mean the source's actions (`action_names`
      order); the other target dims have no counterpart in the source.
    config: the source's PPO config (a dict).
    target_state_names, target_action_names: the target's dims it was built
      for.
    critic, actor: the frozen networks, on normalised source states.
    log_std: the source policy's log std, [1, 1, A_S].
    constant_dims: bool [D_S], the source dims that never varied in its
      training (running variance below `CONSTANT_VAR`).
    constant_inputs: how those dims see target values (`CONSTANT_INPUTS`:
      'mean' at the source's mean, 'clip' through its normaliser, 'centre'
      minus its mean in raw units); `DEFAULT_CONSTANT_INPUTS` ('clip') as
      loaded, see `with_constant_inputs`.
  Methods:
    value(target_obs): V_S on target states.
    policy(target_obs): the source policy's mean and std on target states.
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
    self.sha256 = file_sha256(path)
    self.target_state_names = tuple(target_state_names)
    self.target_action_names = tuple(target_action_names)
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
    if cfg.get('architecture', 'mlp') != 'mlp':
      raise ValueError(f'Source model {path!r} is a {cfg["architecture"]!r} '
                       'network; a source model is an MLP PPO run (a '
                       'modular one transfers as a pretrained model: '
                       'modular.pretrained).')
    if cfg.get('policy_head', 'gaussian') != 'gaussian':
      raise ValueError(f'Source model {path!r} has the '
                       f'{cfg["policy_head"]!r} policy head; a source model '
                       "is a PPO run with the 'gaussian' head (export one "
                       'trained under the paper or gae protocol).')
    self.config = dict(cfg)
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
    self.constant_dims = self.obs_norm.var[0] < CONSTANT_VAR
    self.constant_inputs = DEFAULT_CONSTANT_INPUTS

  def with_constant_inputs(self, mode) -> 'SourceModel':
    """A copy (sharing the frozen networks) that sees constant dims by `mode`.

    Raises:
      ValueError: for a mode not in `CONSTANT_INPUTS`.
    """
    if mode not in CONSTANT_INPUTS:
      raise ValueError(f'Unknown source constant-inputs mode {mode!r}; '
                       f'valid: {", ".join(CONSTANT_INPUTS)}.')
    model = copy.copy(self)
    model.constant_inputs = mode
    return model

  def _inputs(self, target_obs):
    raw = np.asarray(target_obs, dtype=np.float64)[..., self.state_index]
    x = raw
    if self._norm:
      x = self.obs_norm.normalize(raw[None])[0]  # The source's statistics.
      const = self.constant_dims
      if self.constant_inputs == 'mean' and const.any():
        x[..., const] = 0.0  # The source's mean, normalised.
      elif self.constant_inputs == 'centre' and const.any():
        # Centred but not scaled by the near-zero std, nor clipped.
        x[..., const] = raw[..., const] - self.obs_norm.mean[0, const]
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
      mean = self.actor(z).double().numpy().reshape(
          lead + (len(self.action_names),))
    return mean, np.exp(self.log_std.double().numpy().reshape(-1))


def file_sha256(path) -> str:
  """The SHA-256 of a file, hex."""
  digest = hashlib.sha256()
  with open(path, 'rb') as f:
    for block in iter(lambda: f.read(1 << 20), b''):
      digest.update(block)
  return digest.hexdigest()


def load_sources(sources, task, constant_inputs=None, agent=None):
  """`SourceModel`s for `task` from models or `(source_id, path)` pairs.

  Args:
    sources: a sequence of `SourceModel` (as the launcher passes them) or of
      `(source_id, checkpoint_path)` pairs.
    task: the target's `agents.TaskInfo`.
    constant_inputs: how the models see the dims they never saw vary
      (`CONSTANT_INPUTS`); None keeps each model's own.
    agent: the name of the agent that needs them, for the error when there
      are none; None allows none.

  Raises:
    ValueError: for no sources (with `agent`), a model built for another
      target's dims, or a source that does not fit the target.
  """
  if agent is not None and not sources:
    raise ValueError(f'{agent} needs at least one source (source_id, path).')
  models = []
  for source in sources:
    if isinstance(source, SourceModel):
      if (source.target_state_names != tuple(task.state_names)
          or source.target_action_names != tuple(task.action_names)):
        raise ValueError(f'Source {source.source_id} was built for a target '
                         f'with other dims than {task.task_id}.')
      models.append(source)
    else:
      source_id, path = source
      models.append(SourceModel(source_id, path, task.state_names,
                                task.action_names))
  if constant_inputs is not None:
    models = [m.with_constant_inputs(constant_inputs) for m in models]
  return models

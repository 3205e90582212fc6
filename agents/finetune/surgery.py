"""Weight surgery: a source's actor and critic rebuilt in a target's dims.

A source network reads the source's state dims and (the actor) writes its
action dims; the target's reads and writes the target's. Through the
correspondence of `agents.sources.SourceModel` (`state_index`: source input
dim j is target dim `state_index[j]`; `action_index`: source action k is
target action `action_index[k]`):

- first layer (weights [D, H], rows = input dims): target row
  `state_index[j]` is source row j; target dims without a counterpart get
  zero rows, so at the surgery they change nothing and their weights are
  learned from there;
- hidden layers: copied as they are (source and target must share PPO's
  `hidden` and `num_layers`);
- output layer of the actor (weights [H, A], columns = action dims):
  target column `action_index[k]` is source column k, and its bias too;
  extra target action dims get zero weights and bias (mean 0); the log std
  of a mapped dim is the source's, of an extra dim the target's initial
  one;
- the observation normaliser: the source's mean and variance on the mapped
  dims, held until the run's first gradient step
  (`agents.finetune.normalizer`), and the fresh normaliser's prior (mean 0,
  variance 1) on the others, all at the source's count; see
  `normalizer_stats`.

A source dim that never varied in the source's training (a fixed goal's
dims, `SourceModel.constant_dims`) is handled by the same rule as the
source model's (`agents.sources.CONSTANT_INPUTS`), so that the transplanted
network computes what `SourceModel.policy` and `value` compute on every
target state: 'mean' sees them at 0 after normalisation, i.e. they
contribute nothing, so their rows are zero (and their dims keep the prior,
as unmapped dims); 'clip' keeps the rows and the source's statistics;
'centre' keeps the rows and the source's mean with a unit scale (its
variance set to 1 - eps, so that sqrt(var + eps) = 1).

It computes that at the surgery and at every step after it, until the
first gradient step: the carried statistics do not move until then (the
zero rows of the unmapped dims make their statistics irrelevant), so the
first rollout is the source's policy on the target's states, on a g'
target's goal too (where a running update would move the source's
near-zero variance of the goal dims, and with it the goal's input). From
the first gradient step on, every statistic runs, as in the source's own
further training.

Every function here is pure (arrays in, arrays out) except `transplant`,
which writes them into a PPO agent's runs.
"""

import numpy as np
import torch

from agents import sources as sources_lib
from agents.finetune import normalizer as normalizer_lib


def check_compatible(source, target_config, name='finetune'):
  """Raises ValueError unless `source`'s networks fit the target's PPO.

  Args:
    source: a `SourceModel`.
    target_config: the target's `PPOConfig`.
    name: the agent, for the message.
  """
  src = source.config
  if target_config.architecture != 'mlp':
    raise ValueError(
        f"{name}: weight surgery transplants a source's MLP into an MLP; "
        f'ppo.architecture is {target_config.architecture!r} (valid: mlp; a '
        'modular network starts from a pretrained one in '
        'modular_finetune_smp or modular_finetune_transformer).')
  for key in ('hidden', 'num_layers'):
    if src[key] != getattr(target_config, key):
      raise ValueError(
          f'{name}: source {source.source_id} has {key}={src[key]}, the '
          f'target PPO {key}={getattr(target_config, key)}; weight surgery '
          f'needs the same sizes (set ppo.{key}={src[key]}).')
  if target_config.policy_head != 'gaussian':
    raise ValueError(f"{name}: weight surgery needs ppo.policy_head "
                     f"'gaussian' (a mean and a state-independent log std, "
                     f"as the sources'), got {target_config.policy_head!r}.")
  source_norm = bool(src.get('norm_obs', True))
  if source_norm != bool(target_config.norm_obs):
    raise ValueError(f'{name}: source {source.source_id} has norm_obs='
                     f'{source_norm}, the target PPO norm_obs='
                     f'{target_config.norm_obs}; they must agree (valid: '
                     f'ppo.norm_obs={source_norm}).')
  index = np.asarray(source.state_index)
  if len(np.unique(index)) != len(index):
    raise ValueError(f'{name}: source {source.source_id} maps several of its '
                     f'dims to one target dim (state_index {index.tolist()}); '
                     'one target input cannot carry two source inputs.')


def kept_inputs(constant_dims, constant_inputs, norm_obs=True):
  """bool [D_S]: the source inputs whose weight rows are carried over.

  Under 'mean' a constant dim's normalised input is always 0 (its rows
  multiply nothing), so it is dropped; under 'clip' and 'centre' it is
  kept. Without normalisation a source sees every dim raw, whatever the
  rule (`SourceModel`), so every row is kept.
  """
  sources_lib.check_constant_inputs(constant_inputs)
  constant = np.asarray(constant_dims, dtype=bool)
  if not norm_obs or constant_inputs != 'mean':
    return np.ones_like(constant)
  return ~constant


def input_weights(source_w, state_index, target_dim, keep=None):
  """The first layer's weights in target input dims.

  Args:
    source_w: [D_S, H] (rows: the source's input dims).
    state_index: [D_S]; source input j is target input `state_index[j]`.
    target_dim: D_T.
    keep: optional bool [D_S]; rows where False are left at 0.

  Returns:
    [D_T, H]: row `state_index[j]` = `source_w[j]` (where kept), others 0.
  """
  source_w = np.asarray(source_w)
  keep = np.ones(len(state_index), bool) if keep is None else np.asarray(keep)
  out = np.zeros((target_dim,) + source_w.shape[1:], dtype=source_w.dtype)
  index = np.asarray(state_index)
  out[index[keep]] = source_w[keep]
  return out


def output_weights(source_w, source_b, action_index, target_dim):
  """The actor's last layer in target action dims: (weights, bias).

  Args:
    source_w: [H, A_S] (columns: the source's action dims).
    source_b: [..., A_S].
    action_index: [A_S]; source action k is target action
      `action_index[k]`.
    target_dim: A_T.

  Returns:
    ([H, A_T], [..., A_T]): column `action_index[k]` = source column k;
    the other columns and biases 0, so those dims' mean starts at 0.
  """
  source_w, source_b = np.asarray(source_w), np.asarray(source_b)
  w = np.zeros(source_w.shape[:-1] + (target_dim,), dtype=source_w.dtype)
  b = np.zeros(source_b.shape[:-1] + (target_dim,), dtype=source_b.dtype)
  w[..., action_index] = source_w
  b[..., action_index] = source_b
  return w, b


def log_std(source_log_std, action_index, target_dim, init_log_std):
  """[..., A_T]: the source's log std on mapped dims, `init_log_std` else."""
  source_log_std = np.asarray(source_log_std)
  out = np.full(source_log_std.shape[:-1] + (target_dim,),
                float(init_log_std), dtype=source_log_std.dtype)
  out[..., action_index] = source_log_std
  return out


def normalizer_stats(source_mean, source_var, source_count, state_index,
                     target_dim, constant_dims, constant_inputs, eps=1e-8):
  """The target normaliser's (mean [D_T], var [D_T], count, fixed [D_T]) at
  the surgery.

  Mapped dims get the source's mean and variance, and are fixed until the
  run's first gradient step (a 'mean'-rule constant dim excepted: its rows
  are dropped, so it is an unmapped dim; a 'centre'-rule one gets the
  source's mean and variance 1 - eps, a unit scale). Every other target dim
  gets the fresh normaliser's prior, mean 0 and variance 1, and is not
  fixed.

  The count: `RunningNormalizer` keeps one count per run for all its dims,
  and it weighs the statistics held against each new batch. The target
  takes the source's count, so that once released the carried statistics
  move as slowly as they would in the source's own further training (a
  fresh count, 1e-4, would let the first batch replace them outright, and
  the transplanted network's inputs with them). The price: the prior of
  the unmapped dims weighs as much (about 5e4 samples for the shipped
  reacher2 sources, some 50 rollouts of 8 x 128 steps), so those dims stay
  close to raw (mean 0, variance 1) for much of a run; their rows start at
  0 and are learned on that scale.

  Args:
    source_mean, source_var: [D_S] the source normaliser's statistics.
    source_count: its count (a float).
    state_index: [D_S].
    target_dim: D_T.
    constant_dims: bool [D_S] (`SourceModel.constant_dims`).
    constant_inputs: the rule, one of `agents.sources.CONSTANT_INPUTS`.
    eps: the normaliser's epsilon (`RunningNormalizer.eps`).
  """
  sources_lib.check_constant_inputs(constant_inputs)
  source_mean = np.asarray(source_mean, dtype=np.float64)
  source_var = np.asarray(source_var, dtype=np.float64).copy()
  constant = np.asarray(constant_dims, dtype=bool)
  if constant_inputs == 'centre':
    source_var[constant] = 1.0 - eps
  keep = kept_inputs(constant, constant_inputs)
  index = np.asarray(state_index)
  mean, var = np.zeros(target_dim), np.ones(target_dim)
  fixed = np.zeros(target_dim, dtype=bool)
  mean[index[keep]] = source_mean[keep]
  var[index[keep]] = source_var[keep]
  fixed[index[keep]] = True
  return mean, var, float(source_count), fixed


def transplant(agent, source, runs):
  """Writes `source`, rebuilt in the target's dims, into `agent`'s `runs`.

  Every parameter of those runs is set (the actor, the critic, the log
  std) and their normaliser statistics (the carried dims fixed until
  the first gradient step), so nothing of what the runs had learned before remains; the other
  runs are untouched.

  Args:
    agent: an `agents.PPO` (the target), Gaussian head.
    source: a `SourceModel` for the agent's task (its `constant_inputs`
      rule is the one applied).
    runs: indices of the agent's runs to overwrite.
  """
  runs = np.asarray(runs, dtype=np.int64)
  if not len(runs):
    return
  check_compatible(source, agent.config, type(agent).__name__)
  task, cfg = agent.task, agent.config
  keep = kept_inputs(source.constant_dims, source.constant_inputs,
                     cfg.norm_obs)
  idx = torch.as_tensor(runs)
  with torch.no_grad():
    for target_net, source_net, is_actor in (
        (agent.actor, source.actor, True), (agent.critic, source.critic,
                                            False)):
      layers = list(zip(target_net.layers, source_net.layers, strict=True))
      for depth, (mine, theirs) in enumerate(layers):
        w = theirs.weight[0].double().numpy()
        b = theirs.bias[0].double().numpy()
        if depth == 0:
          w = input_weights(w, source.state_index, task.obs_dim, keep)
        if is_actor and depth == len(layers) - 1:
          w, b = output_weights(w, b, source.action_index, task.act_dim)
        mine.weight[idx] = torch.as_tensor(w, dtype=mine.weight.dtype)
        mine.bias[idx] = torch.as_tensor(b, dtype=mine.bias.dtype)
    agent.log_std[idx] = torch.as_tensor(
        log_std(source.log_std[0].double().numpy(), source.action_index,
                task.act_dim, cfg.init_log_std), dtype=agent.log_std.dtype)
  if cfg.norm_obs:
    norm = source.obs_norm
    mean, var, count, fixed = normalizer_stats(
        norm.mean[0], norm.var[0], norm.count[0], source.state_index,
        task.obs_dim, source.constant_dims, source.constant_inputs,
        agent.obs_norm.eps)
    # A plain PPO's normaliser cannot hold dims fixed: it becomes one that
    # can, with the same statistics (`Finetune` builds it so from the start).
    agent.obs_norm = normalizer_lib.carried(agent.obs_norm)
    agent.obs_norm.mean[runs] = mean
    agent.obs_norm.var[runs] = var
    agent.obs_norm.count[runs] = count
    agent.obs_norm.fixed[runs] = fixed

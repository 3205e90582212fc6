"""Which source a baseline transfer agent uses, and that source's actions.

Shared by the baseline transfer agents (`finetune`, `kickstart`,
`source_policy`, `distill`): a source fixed by its id, the paper's eq. (10)
selection on a rollout's states (the pure functions of
`agents.apgt.selection`), the target V-sequence that selection is made
against before the target has a trained critic, and the chosen source's
actions in target action dims. Sources are seen only through
`agents.sources.SourceModel`.
"""

import dataclasses

import numpy as np
import torch

from agents import sources as sources_lib
from agents.apgt import selection
from agents.ppo import learning


@dataclasses.dataclass(frozen=True)
class SourceOptions:
  """Which source a baseline uses, and how it sees the target's dims.

  Attributes:
    source: a source id every run uses (e.g. 'reacher2/G1'); '' selects
      per run by eq. (10) (when, each agent's docstring says).
    source_constants: how the source sees the target's values of the dims
      it never saw vary (`agents.sources.CONSTANT_INPUTS`, as APGT's).
  """

  source: str = ''
  source_constants: str = sources_lib.DEFAULT_CONSTANT_INPUTS

  def __post_init__(self):
    if not isinstance(self.source, str):
      raise ValueError(f"source must be a source id or '', got "
                       f'{self.source!r}.')
    sources_lib.check_constant_inputs(self.source_constants)


def source_index(sources, source_id):
  """The index of the source named `source_id`; None for '' (select).

  Args:
    sources: the agent's `SourceModel`s.
    source_id: a source id such as 'reacher2/G1', or '' (no fixed source).

  Raises:
    ValueError: for an id that is not one of the sources', listing them.
  """
  if source_id in ('', None):
    return None
  ids = [s.source_id for s in sources]
  if source_id not in ids:
    raise ValueError(f'source must be one of the experiment\'s sources '
                     f'{", ".join(ids)} (or \'\' to select by eq. 10), got '
                     f'{source_id!r}.')
  return ids.index(source_id)


def rollout_returns(rewards, terminated, truncated, gamma):
  """Discounted reward-to-go within each episode and the rollout, [T, ...].

  G_t = r_t + gamma (1 - done_t) G_{t+1}, G_T = 0 past the rollout's end,
  with done_t = terminated_t or truncated_t: nothing is bootstrapped, since
  before its first update the target has no critic worth bootstrapping
  from. This is GAE with lambda 1 on zero values, where every TD error is
  the reward (`learning.gae_from_deltas`).
  """
  rewards = np.asarray(rewards, dtype=np.float64)
  zeros = np.zeros_like(rewards)
  _, returns = learning.gae_from_deltas(rewards, terminated, truncated, gamma,
                                        1.0, zeros)
  return returns


def select_on_returns(sources, rollout, gamma):
  """Eq. (10) per run on a first rollout's states, against its discounted
  returns (`rollout_returns`: the untrained critic's stand-in):
  (selected [R], distances [N, R]), as `select`."""
  returns = rollout_returns(rollout.rewards, rollout.terminated,
                            rollout.truncated, gamma)
  return select(sources, per_run(rollout.raw_obs), per_run(returns))


def per_run(x):
  """[T, R, B, ...] -> [R, T * B, ...]: a rollout's steps as each run's
  sequence, in APGT's archive layout."""
  x = np.moveaxis(np.asarray(x), 0, 1)
  return x.reshape((x.shape[0], -1) + x.shape[3:])


def select(sources, states, target_values):
  """Eq. (10) per run over states: (selected [R], distances [N, R]).

  Args:
    sources: N `SourceModel`s.
    states: target states [R, K, D], as the env gave them (`per_run` of a
      rollout's `raw_obs`).
    target_values: the target's V-sequence over the same states [R, K]
      (its critic, or a rollout's returns).

  Returns:
    (selected [R] ints, distances [N, R]), as `selection.select_source`.
  """
  source_values = np.stack([s.value(states) for s in sources])  # [N, R, K]
  return selection.select_source(source_values, target_values)


def source_actions(sources, selected, raw_obs, act_dim, clip=True):
  """Each run's selected source policy on its states, in target dims.

  Args:
    sources: N `SourceModel`s.
    selected: [R] the source index of every run.
    raw_obs: target states [T, R, B, D].
    act_dim: the target's action dims A_T.
    clip: clip the source's mean to [-1, 1], the action it would execute
      (the env clips it; an unclipped mean can lie far outside, and
      distilling toward it drives the policy into saturation,
      docs/plugins.md).

  Returns:
    (mean, std, mask), each [T, R, B, A_T]: on the target dims that mean
    the run's source actions (`action_index`) its mean and std and mask 1;
    elsewhere mean 0, std 1 and mask 0.
  """
  lead = np.asarray(raw_obs).shape[:-1]
  mean = np.zeros(lead + (act_dim,))
  std = np.ones(lead + (act_dim,))
  mask = np.zeros(lead + (act_dim,))
  selected = np.asarray(selected)
  for n, source in enumerate(sources):
    runs = np.flatnonzero(selected == n)
    if not len(runs):
      continue
    src_mean, src_std = source.policy(np.asarray(raw_obs)[:, runs])
    if clip:
      src_mean = np.clip(src_mean, -1.0, 1.0)
    dims = source.action_index
    for full, value in ((mean, src_mean),
                        (std, np.broadcast_to(src_std, src_mean.shape)),
                        (mask, 1.0)):
      part = full[:, runs]  # A copy (fancy indexing): fill, then write back.
      part[..., dims] = value
      full[:, runs] = part
  return mean, std, mask


class SelectedSourceState:
  """Checkpoints keep each run's chosen source (`self.selected` [R]); for
  an agent built on PPO, listed before PPO among its bases."""

  def state_dict(self):
    state = super().state_dict()
    state['selected'] = torch.as_tensor(self.selected)
    return state

  def load_state_dict(self, state):
    super().load_state_dict(state)
    self.selected = state['selected'].numpy().astype(np.int64).copy()

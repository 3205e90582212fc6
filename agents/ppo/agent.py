"""PPO for R independent runs at once: the baseline every method builds on.

One `PPO` object trains `len(seeds)` runs. Their actors and critics are
stacked (`agents.networks.BatchedMLP`, or the architecture
`config.architecture` names: `agents.architectures`), each run with its own generator (for
the initial weights, the exploration noise and the minibatch order), its own
observation normaliser, advantage statistics and gradient clip, so a run's
numbers do not depend on which other runs share the batch
(`tests/test_ppo.py`).

The update (Sec. IV-A; CleanRL's `ppo_continuous_action.py`):
1. collect `num_envs * rollout_length` transitions per run;
2. advantages by GAE (`learning.compute_gae`): a termination stops the
   return, a truncation bootstraps from V of the final observation;
3. `update_epochs` passes of `num_minibatches` minibatches, each minimising
   the clipped surrogate + `vf_coef` * value loss - `ent_coef` * entropy.

Subclasses change one step each, through public hooks that see the stored
rollout as a named `Rollout`: `advantages(rollout)` (the transfer agent
blends in a source critic's TD errors, eqs. 11-13), `batch_extras(rollout)`
(per-step arrays added to every minibatch) and `extra_actor_loss(mb)` (PTF
adds policy distillation).
"""

import dataclasses
from typing import Dict, Optional

import numpy as np
import torch
from torch import nn

from agents import architectures
from agents import checkpoint
from agents import core
from agents import networks
from agents import train_state as train_state_lib
from agents.ppo import learning
from agents.ppo.config import PPOConfig


@dataclasses.dataclass(frozen=True)
class Rollout:
  """The stored rollout an update learns from, as the hooks see it.

  Arrays are views of the agent's buffer (do not write to them), with time
  first: [T, R, B, ...] for T = `rollout_length` steps, R runs, B envs.

  Attributes:
    raw_obs: the observations the actions were chosen on, as the env gave
      them [T, R, B, obs_dim].
    obs: the same, as the networks saw them (normalised) [T, R, B, obs_dim].
    actions: the sampled (unclipped) actions [T, R, B, act_dim]; the env got
      them clipped to [-1, 1].
    log_prob: log pi(a|s) of the behaviour policy [T, R, B] (summed over
      action dims).
    values: V(s_t) of the target critic [T, R, B].
    next_values: V(s_{t+1}) [T, R, B]: of the next state within the
      episode, of the final observation where the episode was truncated, and
      to be ignored where it terminated (see `learning.td_errors`).
    rewards: [T, R, B].
    terminated: [T, R, B] bool; the goal was reached: no bootstrap (and the
      time limit too, where `config.bootstrap_truncation` is False).
    truncated: [T, R, B] bool; the time limit: bootstrap from the final
      observation (all False where `bootstrap_truncation` is False).
    raw_final_obs: the ended episode's last observation where `terminated |
      truncated`, NaN elsewhere [T, R, B, obs_dim].
    raw_next_obs: the observation after the rollout's last step [R, B,
      obs_dim] (after an auto-reset, the new episode's first).
    lengths: None on the rollout loop; on the segments loop, each run's
      segment length [R] (its steps are the first ones, the rest zero) and
      `raw_next_obs` is the observation after each run's last step.
    updating: None on the rollout loop (every run updates); on the
      segments loop, [R] bool, the runs that update on this rollout.
  """

  raw_obs: np.ndarray
  obs: np.ndarray
  actions: np.ndarray
  log_prob: np.ndarray
  values: np.ndarray
  next_values: np.ndarray
  rewards: np.ndarray
  terminated: np.ndarray
  truncated: np.ndarray
  raw_final_obs: np.ndarray
  raw_next_obs: np.ndarray
  lengths: Optional[np.ndarray] = None
  updating: Optional[np.ndarray] = None


class PPO(core.Agent):
  """Proximal policy optimisation with a Gaussian policy, R runs at once."""

  # What a run's future depends on, restored by `load_train_state` into an
  # agent built fresh by the same factory and seeds (`agents.train_state`):
  # networks, optimiser, normaliser, every run's generator, the counters
  # and the rollout stored so far. A subclass adds its own state to it.
  TRAIN_STATE = ('actor', 'critic', 'log_std', 'optimizer', 'obs_norm',
                 '_generators', 'frozen', 'num_updates', '_buf', '_t',
                 '_seg_len', '_seg_ready', '_last_next_obs', '_pending')

  def __init__(self, task: core.TaskInfo, seeds, config=None):
    """Builds the networks and buffers.

    Args:
      task: the task's names and dims.
      seeds: one int seed per run.
      config: a `PPOConfig`, a mapping of its fields, or None for defaults.
    """
    self.task = task
    self.seeds = tuple(int(s) for s in seeds)
    if not self.seeds:
      raise ValueError('PPO needs at least one seed.')
    self.config = PPOConfig.from_any(config)
    cfg = self.config
    self.num_seeds = num_seeds = len(self.seeds)
    self._generators = [torch.Generator().manual_seed(s) for s in self.seeds]
    obs_dim, act_dim = task.obs_dim, task.act_dim
    # The networks (`agents.architectures`): Table II's MLP by default.
    self.architecture = architectures.resolve(cfg.architecture)
    # The tanh-softplus head's network gives the mean and the std's input.
    heads = 2 if cfg.policy_head == 'tanh_softplus' else 1
    self.actor = self.architecture.network(
        self._generators, task, 'actor', heads * act_dim, 0.01, cfg)
    # The Gaussian head's state-independent log std (kept, unused, with the
    # tanh-softplus head, so that every checkpoint has the same keys): one
    # per action dim, or one for all links of a modular architecture.
    std_dims = 1 if self.architecture.shared_log_std else act_dim
    self.log_std = nn.Parameter(
        torch.full((num_seeds, 1, std_dims), float(cfg.init_log_std)))
    self.critic = self.architecture.network(
        self._generators, task, 'critic', 1, 1.0, cfg)
    # foreach: one kernel per step for all parameters instead of ~10 small
    # ops per tensor, with the same numbers as the per-tensor loop
    # (tests/test_ppo.py); `fused=True` would round differently.
    if cfg.loop == 'segments':
      # Runs update at their own times: each steps its own Adam.
      self.optimizer = networks.RunAdam(self.parameters(), cfg.learning_rate,
                                        eps=cfg.adam_eps)
    else:
      self.optimizer = torch.optim.Adam(self.parameters(),
                                        lr=cfg.learning_rate,
                                        eps=cfg.adam_eps, foreach=True)
    self.obs_norm = self.architecture.normalizer(num_seeds, task)
    self.frozen = np.zeros(num_seeds, dtype=bool)
    self.num_updates = np.zeros(num_seeds, dtype=np.int64)
    shape = (cfg.rollout_length, num_seeds, cfg.num_envs)
    self._buf = {
        'obs': np.zeros(shape + (obs_dim,)),        # normalised
        'actions': np.zeros(shape + (act_dim,)),    # unclipped samples
        'log_prob': np.zeros(shape),
        'values': np.zeros(shape),
        'rewards': np.zeros(shape),
        'terminated': np.zeros(shape, dtype=bool),
        'truncated': np.zeros(shape, dtype=bool),
        'final_values': np.zeros(shape),           # V(final obs) if truncated
        'raw_obs': np.zeros(shape + (obs_dim,)),
        'raw_final_obs': np.full(shape + (obs_dim,), np.nan),
    }
    self._t = 0
    # The segments loop: steps stored per run, and which runs' segments
    # ended at the last step (full, or at an episode's end).
    self._seg_len = np.zeros(num_seeds, dtype=np.int64)
    self._seg_ready = np.zeros(num_seeds, dtype=bool)
    self._pending = None
    self._last_next_obs = None

  # -- networks --------------------------------------------------------------

  def parameters(self):
    return (list(self.actor.parameters()) + [self.log_std]
            + list(self.critic.parameters()))

  def _normalize(self, obs):
    if self.config.norm_obs:
      obs = self.obs_norm.normalize(obs)
    return torch.as_tensor(obs, dtype=torch.float32)

  def distribution(self, z):
    """Mean [R, N, act_dim] and log std ([R, 1, act_dim] for the Gaussian
    head, [R, N, act_dim] for the tanh-softplus head) on network inputs z."""
    out = self.actor(z)
    if self.config.policy_head == 'gaussian':
      if self.architecture.shared_log_std:
        return out, self.log_std.expand(-1, -1, self.task.act_dim)
      return out, self.log_std
    a = self.task.act_dim
    # The authors' head: mean tanh(.) (their action_clip is 1), std
    # softplus(.) + 1e-9.
    std = nn.functional.softplus(out[..., a:]) + 1e-9
    return torch.tanh(out[..., :a]), torch.log(std)

  def value(self, obs) -> np.ndarray:
    """V of raw observations [R, B, obs_dim] -> [R, B]."""
    with torch.no_grad():
      return self.critic(self._normalize(obs)).squeeze(-1).double().numpy()

  def value_of_runs(self, obs, runs) -> np.ndarray:
    """V of raw observations [U, N, obs_dim] under the critics (and
    normalisers) of the runs `runs` [U] -> [U, N]."""
    obs = np.asarray(obs, dtype=np.float64)
    if self.config.norm_obs:
      obs = self.obs_norm.normalize(obs, runs)
    z = torch.as_tensor(obs, dtype=torch.float32)
    with torch.no_grad():
      return self.critic.forward_runs(z, torch.as_tensor(runs)).squeeze(
          -1).double().numpy()

  def policy(self, obs):
    """Mean [R, B, act_dim] and log std (see `distribution`) on raw
    observations."""
    with torch.no_grad():
      mean, log_std = self.distribution(self._normalize(obs))
      return mean, log_std.detach()

  # -- acting ------------------------------------------------------------------

  def check_obs(self, obs) -> np.ndarray:
    """`obs` as float64 [R, B, obs_dim].

    Raises:
      ValueError: for any other shape, naming the expected one.
    """
    obs = np.asarray(obs, dtype=np.float64)
    if obs.ndim != 3 or obs.shape[0] != self.num_seeds or (
        obs.shape[2] != self.task.obs_dim):
      raise ValueError(
          f'Expected observations [R, B, obs_dim] = [{self.num_seeds}, B, '
          f'{self.task.obs_dim}] (runs, envs per run, dims of '
          f'{self.task.task_id}), got shape {obs.shape}; for one env of one '
          'run, pass obs[None, None].')
    return obs

  def act(self, obs, deterministic=False):
    """Samples actions for obs [R, B, obs_dim]; returns them clipped to [-1, 1].

    In training mode (the default) the running normaliser folds in `obs`
    and the step is recorded for `observe`. `deterministic=True` returns the
    policy mean and records nothing (evaluation).

    Raises:
      ValueError: if `obs` is not [R, B, obs_dim].
    """
    obs = self.check_obs(obs)
    if deterministic:
      mean, _ = self.policy(obs)
      return np.clip(mean.double().numpy(), -1.0, 1.0)
    if self.config.norm_obs:
      self.obs_norm.update(obs, mask=~self.frozen)
    z = self._normalize(obs)
    with torch.no_grad():
      mean, log_std = self.distribution(z)
      std = torch.exp(log_std)
      noise = torch.stack([
          torch.randn(mean.shape[1:], generator=g) for g in self._generators])
      actions = mean + std * noise
      log_prob = learning.gaussian_log_prob(mean, log_std, actions)
      values = self.critic(z).squeeze(-1)
    self._pending = (obs, z.double().numpy(), actions.double().numpy(),
                     log_prob.double().numpy(), values.double().numpy())
    # The env gets the clipped action; the log-prob is of the unclipped
    # sample, which is what the policy drew (CleanRL does the same).
    return np.clip(self._pending[2], -1.0, 1.0)

  def observe(self, transition: core.Transition) -> None:
    if self._pending is None:
      raise RuntimeError('observe() must follow act().')
    raw_obs, z, actions, log_prob, values = self._pending
    self._pending = None
    buf = self._buf
    t = self.write_index
    buf['raw_obs'][t] = raw_obs
    buf['obs'][t] = z
    buf['actions'][t] = actions
    buf['log_prob'][t] = log_prob
    buf['values'][t] = values
    buf['rewards'][t] = transition.reward
    buf['terminated'][t] = transition.terminated
    buf['truncated'][t] = transition.truncated
    truncated = np.asarray(transition.truncated, dtype=bool)
    buf['raw_final_obs'][t] = np.where(
        (truncated | transition.terminated)[..., None],
        transition.final_obs, np.nan)
    buf['final_values'][t] = 0.0
    if truncated.any() and self.config.bootstrap_truncation:
      # Bootstrap a time-limit end from V of its final observation.
      final = np.where(truncated[..., None], transition.final_obs, 0.0)
      buf['final_values'][t] = np.where(truncated, self.value(final), 0.0)
    self._last_next_obs = np.asarray(transition.next_obs, dtype=np.float64)
    self._t += 1
    if self.config.loop == 'segments':
      self._seg_len += 1
      ended = np.asarray(transition.terminated | truncated).any(-1)
      self._seg_ready = ended | (self._seg_len == self.config.rollout_length)

  # -- learning ----------------------------------------------------------------

  @property
  def write_index(self):
    """Where the step being observed goes in [T, R, ...] rollout arrays: the
    step `rollout_step`, or on the segments loop each run's own next step
    (an index for `array[write_index] = value [R, ...]`)."""
    if self.config.loop == 'segments':
      return (self._seg_len.copy(), np.arange(self.num_seeds))
    return self._t

  @property
  def rollout_step(self) -> int:
    """How many steps of the current rollout are stored (0 after an update).

    During `observe`, before `super().observe(...)`, it is the index t of
    the step being recorded.
    """
    return self._t

  def rollout(self) -> Rollout:
    """The stored rollout (complete when `rollout_step == rollout_length`).

    In the segments loop each run's segment fills its first steps, and the
    steps past its end are zero (zero rewards and values, no episode end):
    their TD errors are 0, and the segment's own end (an episode end, or a
    bootstrap from V of the next observation) closes every sum over it.
    """
    buf = self._buf
    values, rewards = buf['values'], buf['rewards']
    terminated, truncated = buf['terminated'], buf['truncated']
    last_value = self.value(self._last_next_obs)
    next_values = np.empty_like(values)
    if self.config.loop == 'segments':
      valid = self.segment_mask()
      values, rewards = values * valid, rewards * valid
      terminated, truncated = terminated & valid, truncated & valid
      next_values[:-1] = values[1:]
      next_values[-1] = 0.0
      # V(s') after each run's last step: the next observation's.
      runs = np.arange(self.num_seeds)
      next_values[np.maximum(self._seg_len - 1, 0), runs] = last_value
    else:
      next_values[:-1] = values[1:]
      next_values[-1] = last_value
    next_values = np.where(truncated, buf['final_values'], next_values)
    if not self.config.bootstrap_truncation:
      # The time limit counts as terminal: nothing is bootstrapped there.
      terminated, truncated = terminated | truncated, np.zeros_like(truncated)
    segments = self.config.loop == 'segments'
    return Rollout(
        raw_obs=buf['raw_obs'], obs=buf['obs'], actions=buf['actions'],
        log_prob=buf['log_prob'], values=values,
        next_values=next_values, rewards=rewards,
        terminated=terminated, truncated=truncated,
        raw_final_obs=buf['raw_final_obs'],
        raw_next_obs=self._last_next_obs,
        lengths=self._seg_len.copy() if segments else None,
        updating=(self._seg_ready & ~self.frozen) if segments else None)

  def segment_mask(self) -> np.ndarray:
    """[T, R, B] bool: the stored steps of each run's segment (segments
    loop)."""
    steps = np.arange(self.config.rollout_length)[:, None, None]
    return steps < self._seg_len[None, :, None]

  # -- hooks for agents built on PPO --------------------------------------------

  def advantages(self, rollout: Rollout):
    """The actor's advantages and the critic's returns [T, R, B] (GAE)."""
    cfg = self.config
    return learning.compute_gae(
        rollout.rewards, rollout.values, rollout.next_values,
        rollout.terminated, rollout.truncated, cfg.gamma, cfg.gae_lambda)

  def batch_extras(self, rollout: Rollout) -> Dict[str, np.ndarray]:
    """Per-step arrays [T, R, B, ...] to add to every minibatch; PPO: none.

    Called once per update, after `advantages`; each entry reaches
    `extra_actor_loss` as an [R, M, ...] tensor under its key.
    """
    del rollout
    return {}

  def extra_actor_loss(self, mb) -> torch.Tensor:
    """Per-run extra term of the actor loss [R]; PPO has none.

    `mb` holds the minibatch ([R, M, ...] float32 tensors: `obs` (as the
    networks see it), `actions`, `log_prob`, `advantages`, `returns`, and
    every key of `batch_extras`), `mean` and `log_std`, the policy's on it
    (see `distribution`). On the segments loop M is `rollout_length` and
    `valid` [R, M] marks each run's segment: average over it
    (`learning.sample_mean`).
    """
    del mb
    return torch.zeros(self.num_seeds)

  def update(self) -> Optional[Dict[str, np.ndarray]]:
    cfg = self.config
    if cfg.loop == 'segments':
      return self._update_segments()
    if self._t < cfg.rollout_length:
      return None
    rollout = self.rollout()
    advantages, returns = self.advantages(rollout)
    extras = self.batch_extras(rollout)
    buf = self._buf
    n = cfg.rollout_length * cfg.num_envs

    def flat(x):  # [T, R, B, ...] -> [R, T * B, ...]
      x = np.moveaxis(x, 0, 1)
      return torch.as_tensor(
          x.reshape((self.num_seeds, n) + x.shape[3:]), dtype=torch.float32)

    batch = {'obs': flat(buf['obs']), 'actions': flat(buf['actions']),
             'log_prob': flat(buf['log_prob']), 'advantages': flat(advantages),
             'returns': flat(returns)}
    batch.update({k: flat(v) for k, v in extras.items()})
    frozen_state = self._snapshot_frozen()
    mb_size = n // cfg.num_minibatches
    seeds = torch.arange(self.num_seeds)[:, None]
    stats = {k: [] for k in ('losses/policy', 'losses/value',
                             'losses/entropy', 'losses/extra',
                             'losses/approx_kl', 'losses/clip_frac',
                             'losses/grad_norm')}
    for _ in range(cfg.update_epochs):
      order = torch.stack([torch.randperm(n, generator=g)
                           for g in self._generators])
      # One gather per epoch; each minibatch is then a slice of it.
      shuffled = {k: v[seeds, order] for k, v in batch.items()}
      for start in range(0, n, mb_size):
        mb = {k: v[:, start:start + mb_size] for k, v in shuffled.items()}
        mean, log_std = self.distribution(mb['obs'])
        new_log_prob = learning.gaussian_log_prob(mean, log_std,
                                                  mb['actions'])
        adv = mb['advantages']
        if cfg.norm_adv:
          adv = learning.normalize_advantages(adv)
        pg_loss = learning.clipped_surrogate_loss(
            new_log_prob, mb['log_prob'], adv, cfg.clip_coef)
        v_loss = learning.value_loss(self.critic(mb['obs']).squeeze(-1),
                                     mb['returns'])
        # [R, 1] (Gaussian head) or [R, M] (per state): the mean over it.
        entropy = learning.gaussian_entropy(log_std).mean(-1)
        mb['mean'], mb['log_std'] = mean, log_std
        extra = self.extra_actor_loss(mb)
        per_seed = (pg_loss + cfg.vf_coef * v_loss - cfg.ent_coef * entropy
                    + extra)
        self.optimizer.zero_grad()
        # The sum of per-run losses: each run's parameters get the gradient
        # of its own loss alone.
        per_seed.sum().backward()
        grad_norm = self._clip_gradients()
        self.optimizer.step()
        with torch.no_grad():
          log_ratio = new_log_prob - mb['log_prob']
          stats['losses/approx_kl'].append(
              ((log_ratio.exp() - 1) - log_ratio).mean(-1))
          stats['losses/clip_frac'].append(
              ((log_ratio.exp() - 1).abs() > cfg.clip_coef).float().mean(-1))
        stats['losses/policy'].append(pg_loss.detach())
        stats['losses/value'].append(v_loss.detach())
        stats['losses/entropy'].append(entropy.detach())
        stats['losses/extra'].append(extra.detach())
        stats['losses/grad_norm'].append(grad_norm.detach())
    self._restore_frozen(frozen_state)
    self.num_updates += ~self.frozen
    self._t = 0
    return {k: torch.stack(v).mean(0).double().numpy()
            for k, v in stats.items()}

  def _clip_gradients(self) -> torch.Tensor:
    """Clips each run's gradient to `max_grad_norm` (0: no clip); norms."""
    if self.config.max_grad_norm > 0:
      return networks.per_seed_grad_clip_(self.parameters(),
                                          self.config.max_grad_norm)
    grads = [p.grad for p in self.parameters() if p.grad is not None]
    return torch.sqrt(sum(g.pow(2).flatten(1).sum(1) for g in grads))

  def _update_segments(self):
    """The authors' update (`alg/PPO.py`): one actor and one critic step on
    each ended segment, for the runs whose segment ended.

    The critic's target is the segment's discounted return, bootstrapped
    from V(s') after its last step unless that step was terminal: GAE with
    lambda = 1, which the `authors` protocol sets; the actor's advantage is
    that return minus V(s), not standardised (`norm_adv` False there). The
    authors take the actor step, then the critic step, with two Adams; the
    critic's loss does not depend on the actor, and Adam is per parameter,
    so one step of one Adam on the sum of the losses is the same update.
    Their ratio is taken per action dim, ours of the whole action (its log
    probability summed over the dims); at their one step both ratios are 1.
    """
    cfg = self.config
    ready = self._seg_ready & ~self.frozen
    if not self._seg_ready.any():
      return None
    rollout = self.rollout()
    advantages, returns = self.advantages(rollout)
    valid = torch.as_tensor(self.segment_mask()[..., 0].T, dtype=torch.float32)
    count = valid.sum(1).clamp(min=1.0)

    def flat(x):  # [T, R, 1, ...] -> [R, T, ...]
      return torch.as_tensor(np.moveaxis(x, 0, 1)[:, :, 0],
                             dtype=torch.float32)

    def masked_mean(x):  # [R, T] -> [R], over each run's segment.
      return (x * valid).sum(1) / count

    buf = self._buf
    obs = flat(buf['obs'])
    extras = self.batch_extras(rollout)
    mean, log_std = self.distribution(obs)
    new_log_prob = learning.gaussian_log_prob(mean, log_std,
                                              flat(buf['actions']))
    adv = flat(advantages)
    old_log_prob = flat(buf['log_prob'])
    ratio = torch.exp(new_log_prob - old_log_prob)
    pg_loss = masked_mean(torch.maximum(
        -adv * ratio,
        -adv * torch.clamp(ratio, 1 - cfg.clip_coef, 1 + cfg.clip_coef)))
    v_loss = masked_mean(
        0.5 * (self.critic(obs).squeeze(-1) - flat(returns)).pow(2))
    entropy = learning.gaussian_entropy(log_std)
    entropy = masked_mean(entropy.expand_as(valid))
    mb = {'obs': obs, 'actions': flat(buf['actions']),
          'log_prob': old_log_prob, 'advantages': adv,
          'returns': flat(returns), 'mean': mean, 'log_std': log_std,
          'valid': valid}
    mb.update({k: flat(v) for k, v in extras.items()})
    extra = self.extra_actor_loss(mb)
    per_seed = (pg_loss + cfg.vf_coef * v_loss - cfg.ent_coef * entropy
                + extra)
    mask = torch.as_tensor(ready)
    self.optimizer.zero_grad()
    # Runs that do not update contribute nothing and are not stepped.
    (per_seed * mask).sum().backward()
    grad_norm = self._clip_gradients()
    self.optimizer.step(mask)
    self.num_updates += ready
    self._seg_len[self._seg_ready] = 0
    self._seg_ready[:] = False
    nan = torch.full_like(pg_loss, float('nan'))

    def shown(x):  # Metrics of the runs that updated; NaN for the others.
      return torch.where(mask, x.detach(), nan).double().numpy()
    return {'losses/policy': shown(pg_loss), 'losses/value': shown(v_loss),
            'losses/entropy': shown(entropy), 'losses/extra': shown(extra),
            'losses/grad_norm': shown(grad_norm),
            'updated': ready.astype(np.float64)}

  # -- freezing ---------------------------------------------------------------

  def freeze(self, seed_mask):
    self.frozen |= np.asarray(seed_mask, dtype=bool)

  def _snapshot_frozen(self):
    if not self.frozen.any():
      return None
    idx = torch.as_tensor(np.flatnonzero(self.frozen))
    return idx, [p.detach()[idx].clone() for p in self.parameters()]

  def _restore_frozen(self, snapshot):
    # Adam's momentum moves parameters even with zero gradients, so a
    # frozen run's parameters are put back after the update.
    if snapshot is None:
      return
    idx, values = snapshot
    with torch.no_grad():
      for p, v in zip(self.parameters(), values, strict=True):
        p[idx] = v

  # -- checkpoints ---------------------------------------------------------------

  def state_dict(self):
    return {
        'actor': self.actor.state_dict(),
        'critic': self.critic.state_dict(),
        'log_std': self.log_std.detach().clone(),
        'obs_norm': {k: torch.as_tensor(v)
                     for k, v in self.obs_norm.state_dict().items()},
        'optimizer': self.optimizer.state_dict(),
        'num_updates': torch.as_tensor(self.num_updates),
    }

  def load_state_dict(self, state):
    self.actor.load_state_dict(state['actor'])
    self.critic.load_state_dict(state['critic'])
    with torch.no_grad():
      self.log_std.copy_(state['log_std'])
    self.obs_norm.load_state_dict(
        {k: v.numpy() for k, v in state['obs_norm'].items()})
    if 'optimizer' in state:
      self.optimizer.load_state_dict(state['optimizer'])
    self.num_updates = state['num_updates'].numpy().copy()

  def _saved_state(self, saved=None):
    """`TRAIN_STATE`, less the rollout buffer between two rollouts of the
    rollout loop (`saved`: the names a state holds): every row of it is
    written before it is read again (`observe`), so the future does not
    depend on it, and it is most of the state (335 MB at 20 runs on
    insert4/g: `python -m benchmarks.checkpoint_cost`). The segments loop
    keeps it: its runs' segments are part-filled at any update."""
    between = self.config.loop == 'rollout' and (
        self._t == 0 if saved is None else '_buf' not in saved)
    return tuple(n for n in self.TRAIN_STATE if n != '_buf' or not between)

  def train_state(self):
    """Everything needed to continue training exactly (`core.Agent`'s
    docstring): tensors and plain data, for `torch.save`."""
    return train_state_lib.agent_state(self, self._saved_state())

  def load_train_state(self, state):
    """Restores `train_state()`'s tree, in place.

    Raises:
      ValueError: for a state of another agent, task or seeds, or one that
        does not fit.
    """
    attributes = state.get('attributes', {}) if isinstance(state, dict) else {}
    train_state_lib.load_agent_state(self, self._saved_state(attributes),
                                     state)

  def save(self, path, seed_indices=None):
    """Writes a checkpoint; `seed_indices` keeps only those runs."""
    checkpoint.save(path, self, seed_indices)

  def restore(self, path):
    checkpoint.restore(path, self)

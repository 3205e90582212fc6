"""PTF, the option-learning transfer baseline, adapted to heterogeneous tasks.

Yang et al., IJCAI 2020, as the paper compares against it (Sec. IV-A): one
option per source policy, which sees target states reconstructed in its own
layout (`hetero_suite.correspondence`, the paper's reconstruction applied to
PTF "for a fair comparison"), on the same PPO base as every method:

- an option network per run on the target state, a shared hidden layer and
  two heads: option values Q(s, o) and termination probabilities
  beta(s, o);
- intra-option Q-learning from a replay buffer, with a target network
  copied every `target_update_every` updates; the loss covers every option
  that agrees with the executed action (the running option, and every
  source whose mean +- std holds each of its action dims);
- the termination loss beta(s', o) stopgrad(Q(s', o) - max Q(s', .) + xi),
  xi adaptive (the authors' 0.8 times the gap to the second-best option);
- the running option terminates with probability beta; a new one is chosen
  epsilon-greedily, epsilon rising per episode;
- policy distillation added to the PPO actor loss: the cross-entropy between
  the running option's source Gaussian and the target policy over the
  corresponding action dims, weighted by c1 (1 + tanh(3 - c3 episode)) / 2.

Options use their own RNG, so with c1 = 0 the actor and critic learn exactly
as PPO's.
"""

import copy
import dataclasses
from typing import Optional

import numpy as np
import torch

from agents import core
from agents import networks
from agents.ppo import PPO
from agents.ppo import learning as ppo_learning
from agents.ptf import learning
from agents import sources as sources_lib
from hetero_suite import checks


@dataclasses.dataclass(frozen=True)
class PTFOptions:
  """PTF's settings; defaults from the authors' code (tianpeiyang/PTF_code).

  Attributes:
    option_hidden: units of the option network's shared layer (authors: 20).
    option_lr: Adam step of the option and termination updates (our
      reading of the authors' reacher settings: 1e-3).
    option_batch: replay minibatch per option update (authors: 32).
    target_update_every: option updates between target-network copies
      (our reading of the authors' settings: 1000).
    memory_size: replay capacity per run (authors: 200000; 50000 here to
      keep 20 runs in memory).
    learning_starts: env steps per run before option learning (authors'
      `learning_step`: 1000).
    epsilon_start, epsilon_max, epsilon_increment: the greedy probability
      of option choice, rising per episode (authors: 0, 0.9, 0.0005).
    c1: distillation weight (the authors' code: 1e-3; the paper gives none).
    c3: distillation decay rate per episode (authors: 5e-4).
    xi: termination margin; None is the authors' adaptive margin.
    option_grad_clip: per-run gradient norm clip of the option network
      (authors clip each tensor to 0.2).
    source_constants: how a source policy sees the target's values of the
      dims it never saw vary (`agents.sources.CONSTANT_INPUTS`; as APGT's).
  """

  option_hidden: int = 20
  option_lr: float = 1e-3
  option_batch: int = 32
  target_update_every: int = 1000
  memory_size: int = 50_000
  learning_starts: int = 1000
  epsilon_start: float = 0.0
  epsilon_max: float = 0.9
  epsilon_increment: float = 0.0005
  c1: float = 1e-3
  c3: float = 5e-4
  xi: Optional[float] = None
  option_grad_clip: float = 0.2
  source_constants: str = sources_lib.DEFAULT_CONSTANT_INPUTS

  def __post_init__(self):
    for name in ('option_hidden', 'option_batch', 'target_update_every',
                 'memory_size'):
      checks.check_integer(f'PTF option {name}', getattr(self, name))
    if self.c1 < 0 or self.c3 < 0:
      raise ValueError(f'c1 and c3 must be >= 0, got {self.c1}, {self.c3}.')
    sources_lib.check_constant_inputs(self.source_constants)


class OptionNet(torch.nn.Module):
  """Q(s, .) and beta(s, .) for R runs: a shared layer, two heads."""

  def __init__(self, generators, obs_dim, num_options, hidden):
    super().__init__()
    self.shared = networks.BatchedLinear(generators, obs_dim, hidden, 1.0)
    self.q_head = networks.BatchedLinear(generators, hidden, num_options, 1.0)
    self.beta_head = networks.BatchedLinear(generators, hidden, num_options,
                                            1.0)

  def forward(self, x):
    h = torch.relu(self.shared(x))
    # A linear Q head, not the authors' tanh: returns here reach -100.
    return self.q_head(h), torch.sigmoid(self.beta_head(h))


class PTF(PPO):
  """PPO with PTF's option-learned source policy distillation."""

  # PPO's, and the options': their networks and optimisers, their RNGs,
  # the running options and counters (epsilon follows `episodes`), the
  # replay memory (its filled rows, `_replay`) and the rollout's
  # distillation targets.
  TRAIN_STATE = PPO.TRAIN_STATE + (
      'option_net', 'option_target', 'q_optimizer', 'beta_optimizer',
      '_rngs', 'running', 'episodes', 'option_updates', 'env_steps',
      '_choices', '_replay', '_mem_size', '_mem_pos', '_targets')

  def __init__(self, task, seeds, config=None, sources=(), options=None):
    super().__init__(task, seeds, config)
    self.options = core.options_from(PTFOptions, options)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='PTF')
    # Sources of other arms drive different target action dims (a reacher2
    # two motors, an insert4 four), so the distillation target is kept in
    # target dims. Where every source drives the same dims, the loss indexes
    # them (the numbers of the paper's study, whose reacher2 sources all
    # drive motors 0 and 1); otherwise each step carries a mask of the dims
    # its option's source drives.
    first = self.sources[0].action_index
    self._common_dims = torch.as_tensor(first) if all(
        np.array_equal(s.action_index, first) for s in self.sources) else None
    opts, cfg = self.options, self.config
    gens = [torch.Generator().manual_seed(s + 1_000_003) for s in self.seeds]
    num_options = len(self.sources)
    self.option_net = OptionNet(gens, task.obs_dim, num_options,
                                opts.option_hidden)
    self.option_target = copy.deepcopy(self.option_net)
    params = list(self.option_net.parameters())
    # foreach: as PPO's optimizer (the same numbers, fewer ops per step).
    self.q_optimizer = torch.optim.Adam(params, lr=opts.option_lr,
                                        foreach=True)
    self.beta_optimizer = torch.optim.Adam(params, lr=opts.option_lr,
                                           foreach=True)
    self._rngs = [np.random.default_rng(s + 1_000_003) for s in self.seeds]
    shape = (self.num_seeds, cfg.num_envs)
    self.running = np.full(shape, -1)                 # No option yet.
    self.episodes = np.zeros(self.num_seeds, dtype=np.int64)
    self.option_updates = 0
    self.env_steps = 0
    self._choices = np.zeros((self.num_seeds, num_options))
    cap, d = opts.memory_size, task.obs_dim
    self._mem = {'s': np.zeros((self.num_seeds, cap, d), np.float32),
                 's2': np.zeros((self.num_seeds, cap, d), np.float32),
                 'r': np.zeros((self.num_seeds, cap), np.float32),
                 'done': np.zeros((self.num_seeds, cap), bool),
                 'agree': np.zeros((self.num_seeds, cap, num_options), bool)}
    self._mem_size, self._mem_pos = 0, 0
    tbr = (cfg.rollout_length,) + shape + (task.act_dim,)
    # The running option's source policy at every step of the rollout, in
    # target action dims, and which dims it drives: the distillation
    # targets (`batch_extras`).
    self._targets = {'src_mean': np.zeros(tbr), 'src_std': np.ones(tbr)}
    if self._common_dims is None:
      self._targets['src_mask'] = np.zeros(tbr)

  @property
  def _replay(self):
    """The replay memory's filled rows [R, n, ...] (a checkpoint's part of
    it: the rows past them are still the zeros they started as)."""
    return {k: v[:, :self._mem_size] for k, v in self._mem.items()}

  @_replay.setter
  def _replay(self, rows):
    for key, value in rows.items():
      self._mem[key][:, :value.shape[1]] = value

  # -- options -----------------------------------------------------------------

  @property
  def epsilon(self):
    """Greedy probability of each run's option choice [R]."""
    o = self.options
    return np.minimum(o.epsilon_max,
                      o.epsilon_start + o.epsilon_increment * self.episodes)

  def _option_outputs(self, obs):
    with torch.no_grad():
      q, beta = self.option_net(torch.as_tensor(obs, dtype=torch.float32))
    return q.double().numpy(), beta.double().numpy()

  def _choose(self, obs, mask):
    """Epsilon-greedy options for the envs where `mask` [R, B] is True."""
    if not mask.any():
      return
    q, _ = self._option_outputs(obs)
    greedy = q.argmax(-1)
    for r, rng in enumerate(self._rngs):
      if not mask[r].any():
        continue  # A run draws only for its own choices: runs independent.
      u = rng.uniform(size=mask.shape[1])
      random = rng.integers(len(self.sources), size=mask.shape[1])
      choice = np.where(u < self.epsilon[r], greedy[r], random)[mask[r]]
      self.running[r, mask[r]] = choice
      np.add.at(self._choices[r], choice, 1)

  def act(self, obs, deterministic=False):
    obs = self.check_obs(obs)
    if not deterministic:
      self._choose(obs, self.running < 0)
      self._running_at_act = self.running.copy()
    return super().act(obs, deterministic)

  def observe(self, transition):
    t = self.write_index
    super().observe(transition)
    obs = np.asarray(transition.obs, dtype=np.float64)
    options = self._running_at_act
    # The running option's source policy on this step's states: the
    # distillation target of the PPO update (stored with the rollout).
    src = {k: np.zeros(v.shape[1:]) for k, v in self._targets.items()}
    src['src_std'][:] = 1.0
    agree = np.zeros(options.shape + (len(self.sources),), bool)
    # The executed (clipped) actions.
    actions = np.asarray(transition.actions, dtype=np.float64)
    for n, source in enumerate(self.sources):
      mean, std = source.policy(obs)
      dims = source.action_index
      agree[..., n] = learning.agrees(actions[..., dims], mean, std) | (
          options == n)
      runs, envs = np.nonzero(options == n)
      cells = (runs[:, None], envs[:, None], dims[None, :])
      src['src_mean'][cells] = mean[runs, envs]
      src['src_std'][cells] = np.broadcast_to(std, mean.shape)[runs, envs]
      if 'src_mask' in src:
        src['src_mask'][cells] = 1.0
    for k, v in src.items():
      self._targets[k][t] = v

    ended = np.asarray(transition.terminated) | np.asarray(
        transition.truncated)
    next_state = np.where(ended[..., None],
                          np.nan_to_num(transition.final_obs),
                          transition.next_obs)
    self._remember(obs, transition.reward, transition.terminated, next_state,
                   agree)
    self._update_termination(next_state, options,
                             np.asarray(transition.terminated))
    self.env_steps += 1
    if self.env_steps * self.config.num_envs > self.options.learning_starts:
      self._update_option_values()
    # Option switching: ended episodes start afresh on their first state;
    # a running option terminates with probability beta(s', o).
    self.episodes += ended.sum(axis=1)
    next_obs = np.asarray(transition.next_obs, dtype=np.float64)
    _, beta = self._option_outputs(next_obs)
    beta_o = np.take_along_axis(beta, options[..., None], -1)[..., 0]
    u = np.stack([rng.uniform(size=beta_o.shape[1]) for rng in self._rngs])
    self._choose(next_obs, ended | (u < beta_o))

  def _remember(self, s, r, done, s2, agree):
    cap = self.options.memory_size
    b = s.shape[1]
    idx = (self._mem_pos + np.arange(b)) % cap
    self._mem['s'][:, idx] = s
    self._mem['s2'][:, idx] = s2
    self._mem['r'][:, idx] = r
    self._mem['done'][:, idx] = done
    self._mem['agree'][:, idx] = agree
    self._mem_pos = (self._mem_pos + b) % cap
    self._mem_size = min(cap, self._mem_size + b)

  def _update_termination(self, s2, options, terminated):
    """One step on beta(s', o) stopgrad(Q(s', o) - max Q(s', .) + xi).

    Every run steps every time (a run with no live env gets a zero
    gradient), so that Adam's shared step count, and a run's updates, do not
    depend on the other runs in the batch.
    """
    keep = torch.as_tensor(~terminated, dtype=torch.float32)
    q_next, beta_next = self.option_net(torch.as_tensor(s2,
                                                        dtype=torch.float32))
    option = torch.as_tensor(options)
    beta_o = torch.gather(beta_next, -1, option.unsqueeze(-1)).squeeze(-1)
    loss = learning.termination_loss(beta_o, q_next, option, self.options.xi)
    per_run = (loss * keep).sum(-1) / keep.sum(-1).clamp(min=1.0)
    self.beta_optimizer.zero_grad()
    per_run.sum().backward()
    networks.per_seed_grad_clip_(list(self.option_net.parameters()),
                                 self.options.option_grad_clip)
    self.beta_optimizer.step()

  def _update_option_values(self):
    """One intra-option Q-learning step on a replay minibatch per run."""
    opts = self.options
    idx = np.stack([rng.integers(self._mem_size, size=opts.option_batch)
                    for rng in self._rngs])

    runs = np.arange(self.num_seeds)[:, None]

    def take(key):  # Run r's rows idx[r] of its own memory.
      return torch.as_tensor(self._mem[key][runs, idx])

    s, s2, r, done = take('s'), take('s2'), take('r'), take('done')
    agree = take('agree').float()
    with torch.no_grad():
      q_online_next, beta_next = self.option_net(s2)
      q_target_next, _ = self.option_target(s2)
      target = learning.option_value_target(
          r, done, q_target_next, q_online_next, beta_next, self.config.gamma)
    q, _ = self.option_net(s)
    loss = (agree * (target - q).pow(2)).sum(-1).mean(-1)        # [R]
    self.q_optimizer.zero_grad()
    loss.sum().backward()
    networks.per_seed_grad_clip_(list(self.option_net.parameters()),
                                 opts.option_grad_clip)
    self.q_optimizer.step()
    self.option_updates += 1
    if self.option_updates % opts.target_update_every == 0:
      self.option_target.load_state_dict(self.option_net.state_dict())

  # -- distillation --------------------------------------------------------------

  def batch_extras(self, rollout):
    del rollout
    return self._targets

  def extra_actor_loss(self, mb):
    """Per run: w(episode) * mean H(pi_source(.|s~), pi_theta(.|s))."""
    weight = torch.as_tensor(learning.distillation_weight(
        self.episodes, self.options.c1, self.options.c3), dtype=torch.float32)
    if self._common_dims is not None:
      d = self._common_dims
      ce = learning.gaussian_cross_entropy(
          mb['src_mean'][..., d], mb['src_std'][..., d], mb['mean'][..., d],
          mb['log_std'][..., d])
    else:  # Over the dims the running option's source drives (the mask).
      ce = learning.gaussian_cross_entropy(mb['src_mean'], mb['src_std'],
                                           mb['mean'], mb['log_std'],
                                           mask=mb['src_mask'])
    return weight * ppo_learning.sample_mean(ce, mb.get('valid'))

  def update(self):
    metrics = super().update()
    if metrics is not None:
      metrics['selection/counts'] = self._choices.copy()
      metrics['selection/source'] = self._choices.argmax(1).astype(float)
      metrics['options/epsilon'] = self.epsilon
      if 'updated' in metrics:  # Segments loop: the runs that updated.
        self._choices[metrics['updated'] > 0] = 0
      else:
        self._choices[:] = 0
    return metrics

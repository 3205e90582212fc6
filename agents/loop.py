"""The training loop: any `agents.core.Agent` on a seed-batched VectorEnv.

A job can be stopped mid-way and resumed bit for bit. After each update
that returned metrics, `train` calls `on_checkpoint(loop_state)`; a caller
that checkpoints then saves three trees, each of tensors and plain data
(`agents.train_state`), and resumes from them:

    def on_checkpoint(loop_state):
      torch.save({'agent': agent.train_state(),
                  'env': train_state.encode(venv.get_state()),
                  'loop': loop_state()}, path)
    ...
    saved = torch.load(path, weights_only=True)
    agent = make_agent(...)               # fresh, same factory and seeds
    venv = make_venv(...)                 # fresh, same task and seeds
    agent.load_train_state(saved['agent'])
    venv.set_state(train_state.decode(saved['env']))
    log = train(agent, venv, ..., resume=saved['loop'])
"""

import dataclasses
import functools
from typing import Any, Callable, Optional

import numpy as np

from agents import core
from agents import train_state


@dataclasses.dataclass
class EpisodeLog:
  """The first `episodes` learning episodes of every run.

  Attributes:
    returns: [R, E] undiscounted episode returns.
    success: [R, E] bool, whether each episode reached the goal.
    lengths: [R, E] control steps.
    env_steps: [R] control steps each run took to finish its E episodes.
    starts: [R, E] the loop step (0 for the first) at which each episode
      began, and envs [R, E] the run's env (0..B-1) it ran in: episode k is
      the k-th to *end*, so with B envs the first entries are the run's
      quick episodes (its successes); ordered by (start, env) instead, a
      learning curve does not depend on the order in which episodes end
      (`launch.scoring.results.curve`). -1 for entries of a loop resumed
      from a state saved before they were recorded.
  """

  returns: np.ndarray
  success: np.ndarray
  lengths: np.ndarray
  env_steps: np.ndarray
  starts: Optional[np.ndarray] = None
  envs: Optional[np.ndarray] = None

  def __post_init__(self):
    for name in ('starts', 'envs'):
      if getattr(self, name) is None:
        setattr(self, name, np.full(self.returns.shape, -1, dtype=np.int64))


BUDGET_UNITS = ('episodes', 'updates')


def step(agent, venv, obs, shape):
  """One control step of every env: the agent acts on `obs` [R, B, D] and
  observes the transition. Returns (next_obs [R, B, D], terminated [R * B],
  truncated [R * B], info) as the VectorEnv gave them (flat)."""
  actions = agent.act(obs)
  next_obs, reward, terminated, truncated, info = venv.step(
      actions.reshape(venv.num_envs, -1))
  next_obs = next_obs.reshape(shape + (-1,))
  agent.observe(core.Transition(
      obs=obs, actions=actions, reward=reward.reshape(shape),
      terminated=terminated.reshape(shape),
      truncated=truncated.reshape(shape), next_obs=next_obs,
      final_obs=info['final_observation'].reshape(shape + (-1,))))
  return next_obs, terminated, truncated, info


LOOP_FORMAT = 'hetero-suite-loop/1'


def train(agent: core.Agent, venv, num_seeds: int, episodes: int,
          on_update: Optional[Callable[[dict, np.ndarray], None]] = None,
          on_episodes: Optional[Callable[..., None]] = None,
          max_env_steps: Optional[int] = None,
          budget_unit: str = 'episodes',
          on_checkpoint: Optional[Callable[[Callable[[], Any]], None]] = None,
          resume: Optional[Any] = None) -> EpisodeLog:
  """Trains until every run has completed `episodes` learning episodes.

  With `budget_unit` 'updates' the budget counts updates instead, the
  paper's episode counter e read as Algorithm 1 counts it (one per pass of
  collect, select, update): every run trains for `episodes` updates, and
  the log's entry k of a run is the episode during which its update k came
  (an episode that spans several updates fills several entries), so that
  phases and curves are over updates. It needs one env per run and an
  agent that counts its updates per run (`num_updates`, as PPO does).

  Args:
    agent: R = `num_seeds` runs.
    venv: a `hetero_suite.VectorEnv` of R * B sub-envs, run r owning
      `[r * B, (r + 1) * B)` (see `VectorEnv.for_seeds`).
    num_seeds: R.
    episodes: learning episodes per run. A run that has them is frozen
      (`agent.freeze`): it stops learning, so its model and its first
      `episodes` episodes do not depend on the other runs in the batch.
    on_update: optional `on_update(metrics, episodes_done [R])` after each
      update.
    on_episodes: optional `on_episodes(runs, returns, success, lengths)`
      with arrays of the learning episodes that just ended (those within
      the budget) and their control steps (None with `budget_unit`
      'updates', where one episode can fill several entries).
    max_env_steps: optional cap on loop iterations, i.e. control steps of
      every env (a benchmark's budget, or a safety net); a resumed loop
      counts the steps before the stop.
    budget_unit: 'episodes' or 'updates' (see above).
    on_checkpoint: optional `on_checkpoint(loop_state)`, called after each
      update that returned metrics (after `on_update`): the moment an
      agent's `train_state()` is taken. `loop_state()`, called during the
      callback, returns the loop's own state as tensors and plain data
      (`agents.train_state.encode`d, ready for `torch.save`): the log so
      far, the budget's counters, the steps taken and the observations the
      next step acts on. An exception it raises propagates (a stopped job).
    resume: a `loop_state()` tree (as saved, or decoded) to continue from,
      instead of resetting the envs: the caller has restored the agent
      (`load_train_state`) and the envs (`VectorEnv.set_state`) saved with
      it.

  Returns:
    An `EpisodeLog`.

  Raises:
    ValueError: for a bad budget or split, or a `resume` state of another
      budget, unit or shape.
  """
  if episodes < 1:
    raise ValueError(f'episodes must be >= 1, got {episodes}.')
  num_envs = venv.num_envs // num_seeds
  if num_envs * num_seeds != venv.num_envs:
    raise ValueError(f'{venv.num_envs} sub-envs do not split into '
                     f'{num_seeds} runs.')
  if budget_unit not in BUDGET_UNITS:
    raise ValueError(f'budget_unit must be one of {", ".join(BUDGET_UNITS)}, '
                     f'got {budget_unit!r}.')
  if budget_unit == 'updates':
    if num_envs != 1 or not hasattr(agent, 'num_updates'):
      raise ValueError("budget_unit 'updates' needs one env per run and an "
                       'agent that counts its updates (num_updates), got '
                       f'{num_envs} envs per run and {type(agent).__name__}.')
    return _train_updates(agent, venv, num_seeds, episodes, on_update,
                          on_episodes, max_env_steps, on_checkpoint, resume)
  shape = (num_seeds, num_envs)
  if resume is None:
    log = _empty_log(num_seeds, episodes)
    done_count = np.zeros(num_seeds, dtype=np.int64)
    obs = venv.reset().reshape(shape + (-1,))
    steps = 0
  else:
    log, counters, obs, steps = _resumed(resume, 'episodes', episodes, shape,
                                         ('done_count',))
    done_count = counters['done_count']
    if max_env_steps is not None and steps >= max_env_steps:
      return log
  while (done_count < episodes).any():
    active = done_count < episodes
    log.env_steps += active * num_envs
    next_obs, terminated, truncated, info = step(agent, venv, obs, shape)
    ended = (terminated | truncated).reshape(shape)
    if ended.any():
      runs, envs = np.nonzero(ended)
      flat = runs * num_envs + envs
      rec_runs = []
      for r, i in zip(runs, flat, strict=True):
        k = done_count[r]
        if k < episodes:
          log.returns[r, k] = info['episode_return'][i]
          log.success[r, k] = info['success'][i]
          log.lengths[r, k] = info['episode_length'][i]
          log.starts[r, k] = steps - info['episode_length'][i] + 1
          log.envs[r, k] = i - r * num_envs
          rec_runs.append((r, k))
          done_count[r] += 1
      if on_episodes is not None and rec_runs:
        r, k = np.asarray(rec_runs).T
        on_episodes(r, log.returns[r, k], log.success[r, k],
                    log.lengths[r, k])
      newly_done = (done_count >= episodes) & active
      if newly_done.any():
        agent.freeze(newly_done)
    metrics = agent.update()
    if metrics is not None:
      if on_update is not None:
        on_update(metrics, done_count.copy())
      if on_checkpoint is not None:
        # The state after this iteration: `next_obs` is the next step's input.
        on_checkpoint(functools.partial(
            _loop_state, 'episodes', episodes, log,
            {'done_count': done_count}, next_obs, steps + 1))
    obs = next_obs
    steps += 1
    if max_env_steps is not None and steps >= max_env_steps:
      break
  return log


def _empty_log(num_seeds, budget):
  return EpisodeLog(np.zeros((num_seeds, budget)),
                    np.zeros((num_seeds, budget), dtype=bool),
                    np.zeros((num_seeds, budget), dtype=np.int64),
                    np.zeros(num_seeds, dtype=np.int64))


def _loop_state(unit, budget, log, counters, obs, steps):
  """The loop's state as `on_checkpoint`'s `loop_state()` returns it."""
  return train_state.encode({
      'format': LOOP_FORMAT, 'budget_unit': unit, 'budget': int(budget),
      'log': dataclasses.asdict(log), 'counters': counters,
      'obs': obs, 'steps': int(steps)}, 'loop state')


def _resumed(resume, unit, budget, shape, counter_names):
  """(log, counters, obs, steps) of a `_loop_state` tree, checked against
  this call's budget, unit and [R, B].

  Raises:
    ValueError: one line naming every difference.
  """
  state = train_state.decode(resume)
  if not isinstance(state, dict) or state.get('format') != LOOP_FORMAT:
    raise ValueError(f'resume is not a loop state (format {LOOP_FORMAT}).')
  obs = np.asarray(state['obs'])
  diff = [f'{what} {saved!r} (this call: {mine!r})' for what, saved, mine in (
      ('budget_unit', state['budget_unit'], unit),
      ('budget', state['budget'], budget),
      ('runs x envs', tuple(obs.shape[:2]), shape),
      ('counters', sorted(state['counters']), sorted(counter_names)))
          if saved != mine]
  if diff:
    raise ValueError(f'The loop state to resume from is of another job: '
                     f'{", ".join(diff)}.')
  return (EpisodeLog(**state['log']), state['counters'], obs,
          int(state['steps']))


def _train_updates(agent, venv, num_seeds, updates, on_update, on_episodes,
                   max_env_steps, on_checkpoint=None, resume=None):
  """`train` with the budget counted in updates (one env per run)."""
  shape = (num_seeds, 1)
  if resume is None:
    log = _empty_log(num_seeds, updates)
    # Entries with their episode.
    filled = np.zeros(num_seeds, dtype=np.int64)
    # The entries of the updates made during each run's current episode.
    pending = [[] for _ in range(num_seeds)]
    obs = venv.reset().reshape(shape + (-1,))
    steps = 0
  else:
    log, counters, obs, steps = _resumed(resume, 'updates', updates, shape,
                                         ('filled', 'pending'))
    filled = counters['filled']
    pending = [[int(k) for k in p] for p in counters['pending']]
    if max_env_steps is not None and steps >= max_env_steps:
      return log
  while (filled < updates).any():
    log.env_steps += filled < updates
    next_obs, terminated, truncated, info = step(agent, venv, obs, shape)
    # The update first: one made at an episode's last step is that
    # episode's.
    before = np.array(agent.num_updates)
    metrics = agent.update()
    for r in np.flatnonzero(np.asarray(agent.num_updates) > before):
      if before[r] < updates:
        pending[r].append(int(before[r]))
    reached = (np.asarray(agent.num_updates) >= updates) & (before < updates)
    if reached.any():
      agent.freeze(reached)  # Acts on to its episode's end, learns no more.
    ended = terminated | truncated
    rec = []
    for r in np.flatnonzero(ended):
      for k in pending[r]:
        log.returns[r, k] = info['episode_return'][r]
        log.success[r, k] = info['success'][r]
        log.lengths[r, k] = info['episode_length'][r]
        log.starts[r, k] = steps - info['episode_length'][r] + 1
        log.envs[r, k] = 0
        rec.append((r, k))
      filled[r] += len(pending[r])
      pending[r] = []
    if on_episodes is not None and rec:
      r, k = np.asarray(rec).T
      on_episodes(r, log.returns[r, k], log.success[r, k], None)
    if metrics is not None:
      if on_update is not None:
        on_update(metrics, filled.copy())
      if on_checkpoint is not None:
        on_checkpoint(functools.partial(
            _loop_state, 'updates', updates, log,
            {'filled': filled, 'pending': pending}, next_obs, steps + 1))
    obs = next_obs
    steps += 1
    if max_env_steps is not None and steps >= max_env_steps:
      break
  return log

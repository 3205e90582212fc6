"""VectorEnv: a batch of one suite task, stepped near raw MuJoCo speed.

The dm_control wrapper costs about 30x a bare `mj_step` on these small models
(named indexing, observation dicts, context managers per step). VectorEnv keeps
one real dm_control environment per sub-env, from `hetero_suite.load`, and
uses it for everything but the step itself:

- resets run the task's own `initialize_episode` through the environment's
  `reset()`, so goals, walls and initial arms come from the same code and the
  same RNG stream as a dm_control env with the same seed;
- a step sets each sub-env's controls and advances its `MjData` with
  `mj_step` (equal to dm_control's legacy step sequence, see `_step_physics`),
  bypassing only the Python wrapper;
- observation, reward and termination are the pure batched functions of
  `hetero_suite.arm`, the same ones the dm_control task calls.

So a VectorEnv is step-for-step equal to `num_envs` dm_control envs built with
the seeds `env_seeds` (bit for bit, float64; `tests/test_vector.py`).

Auto-reset (same-step, as SB3's VecEnv): when sub-env i ends, `step` returns
the first observation of its next episode in `obs[i]` and the last
observation of the ended episode in `info['final_observation'][i]`; bootstrap
a truncated episode from the latter. `info['success'][i]` says whether an
ended episode reached the goal (False for sub-envs that go on).

Mid-job checkpoints: `get_state()` returns everything the next steps and
resets depend on (MuJoCo's integration state, the goal in the model, each
task's RNG, the batch's buffers) as numpy and plain data, and `set_state`
puts it into a VectorEnv built with the same arguments, after which it
steps on bit for bit as the one that saved it (`tests/test_train_state.py`).
"""

from typing import NamedTuple

from absl import logging
import mujoco
import numpy as np
from dm_control.rl import control

import hetero_suite
from hetero_suite import arm
from hetero_suite import checks
from hetero_suite import goals
from hetero_suite import specs

STATE_FORMAT = 'hetero-suite-vector-env/1'
# All of MuJoCo's state that `mj_step` reads: time, qpos, qvel, act, the
# constraint solver's warmstart, ctrl, applied forces, ...
_MJ_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
# What a reset writes into the model (`ArmTask.place_goal`: the goal geom's
# position, the insert wall's orientation), kept whole: a few rows each.
_MODEL_FIELDS = ('geom_pos', 'body_quat')


class _Views(NamedTuple):
  """One sub-env's MuJoCo structs and the views the hot loop reads and
  writes (a tuple, so the loop unpacks it as fast as a plain one)."""

  model: mujoco.MjModel
  data: mujoco.MjData
  ctrl: np.ndarray          # [act_dim], written each step.
  qpos: np.ndarray          # The arm's joint angles [act_dim].
  qvel: np.ndarray          # [act_dim].
  tip: np.ndarray           # The fingertip's position [3].
  warnings: np.ndarray      # MuJoCo's warning counters.


class VectorEnv:
  """`num_envs` copies of one task, stepped together.

  Attributes:
    num_envs: number of sub-envs.
    state_spec: `StateSpec` naming the observation dims.
    action_spec: `StateSpec` naming the action dims (`motor/i`).
    obs_dim: `state_spec.size`.
    act_dim: `action_spec.size`.
    env_seeds: the seed of each sub-env's task RNG; a dm_control env loaded
      with `task_kwargs={'random': env_seeds[i]}` replays sub-env i.
    success: bool [num_envs], whether each sub-env's last ended episode
      reached the goal.
  """

  def __init__(self, domain_name, task_name, num_envs, seed=None,
               task_kwargs=None, env_seeds=None):
    """Builds the sub-envs.

    Args:
      domain_name: as `hetero_suite.load`, e.g. `insert4`.
      task_name: as `hetero_suite.load`, e.g. `g`.
      num_envs: number of sub-envs, at least 1.
      seed: int seed from which each sub-env's seed is drawn, or None for a
        fresh one.
      task_kwargs: optional task kwargs (`time_limit`, `include_velocity`);
        `random` is set per sub-env from `seed`.
      env_seeds: optional explicit seed for every sub-env (length
        `num_envs`), instead of drawing them from `seed`.

    Raises:
      ValueError: for `num_envs < 1`, `random` in `task_kwargs`, or any bad
        argument `hetero_suite.load` rejects.
    """
    checks.check_integer('num_envs', num_envs)
    task_kwargs = dict(task_kwargs or {})
    if 'random' in task_kwargs:
      raise ValueError('VectorEnv seeds its sub-envs from `seed`; do not pass '
                       "task_kwargs['random'].")
    self.num_envs = int(num_envs)
    if env_seeds is None:
      env_seeds = np.random.SeedSequence(seed).generate_state(self.num_envs)
    elif len(env_seeds) != self.num_envs:
      raise ValueError(f'env_seeds has {len(env_seeds)} seeds for '
                       f'{self.num_envs} sub-envs.')
    self.env_seeds = tuple(int(s) for s in env_seeds)
    self._envs = [
        hetero_suite.load(domain_name, task_name,
                          task_kwargs=dict(task_kwargs, random=s))
        for s in self.env_seeds]
    env = self._envs[0]
    self.state_spec = specs.state_spec(env)
    self.action_spec = specs.action_spec(env)
    self.obs_dim = self.state_spec.size
    self.act_dim = self.action_spec.size
    self.domain_name, self.task_name = domain_name, task_name

    physics = env.physics
    self._n_sub_steps = control.compute_n_steps(arm.CONTROL_TIMESTEP,
                                                physics.timestep())
    time_limit = task_kwargs.get('time_limit', arm.DEFAULT_TIME_LIMIT)
    # As control.Environment computes its step limit.
    self._step_limit = time_limit / (physics.timestep() * self._n_sub_steps)
    self._include_velocity = env.task.include_velocity
    self._tip_id = physics.model.name2id('fingertip', 'geom')
    self._goal_id = physics.model.name2id('goal', 'geom')
    n = self.act_dim
    self._qpos = np.zeros((self.num_envs, n))
    self._qvel = np.zeros((self.num_envs, n))
    self._tip = np.zeros((self.num_envs, 3))
    self._goal = np.zeros((self.num_envs, 3))
    self._steps = np.zeros(self.num_envs, dtype=np.int64)
    self._returns = np.zeros(self.num_envs)
    self._obs = None
    self.success = np.zeros(self.num_envs, dtype=bool)
    self._no_warnings = bytes(env.physics.data.warning.number.nbytes)
    # Views into each sub-env's MjData, made once: MuJoCo never reallocates
    # them, and building a view per step costs as much as the copy.
    self._views = []
    for e in self._envs:
      m, d = e.physics.model.ptr, e.physics.data.ptr
      self._views.append(_Views(m, d, d.ctrl, d.qpos[:n], d.qvel[:n],
                                d.geom_xpos[self._tip_id], d.warning.number))

  @classmethod
  def for_seeds(cls, domain_name, task_name, seeds, envs_per_seed,
                task_kwargs=None):
    """One VectorEnv for several independent runs (seeds).

    Sub-envs `[k * envs_per_seed, (k + 1) * envs_per_seed)` belong to run
    `seeds[k]`, and their seeds depend on `seeds[k]` alone, so a run's
    environments are the same whichever other runs share the batch.
    """
    env_seeds = [s for seed in seeds for s in
                 np.random.SeedSequence(int(seed)).generate_state(
                     envs_per_seed)]
    return cls(domain_name, task_name, len(seeds) * envs_per_seed,
               task_kwargs=task_kwargs, env_seeds=env_seeds)

  # -------------------------------------------------------------------------

  def _read(self, i):
    """Copies sub-env i's state into the batch buffers."""
    views = self._views[i]
    self._qpos[i] = views.qpos
    self._qvel[i] = views.qvel
    self._tip[i] = views.tip
    # Fixed within an episode.
    self._goal[i] = views.data.geom_xpos[self._goal_id]

  def _observe(self, rows=None):
    """Flat observations from the batch buffers (all rows, or `rows`)."""
    sel = slice(None) if rows is None else rows
    obs = arm.observation(
        self._qpos[sel], self._tip[sel], self._goal[sel],
        self._qvel[sel] if self._include_velocity else None)
    return self.state_spec.flatten(obs)

  def _reset_env(self, i):
    self._envs[i].reset()
    self._read(i)
    self._steps[i] = 0
    self._returns[i] = 0.0

  def reset(self):
    """Resets every sub-env; returns observations [num_envs, obs_dim]."""
    for i in range(self.num_envs):
      self._reset_env(i)
    self.success[:] = False
    self._obs = self._observe()
    return self._obs.copy()

  def check_actions(self, actions):
    """Returns `actions` as float64 [num_envs, act_dim] or raises ValueError."""
    actions = np.asarray(actions, dtype=np.float64)
    shape = (self.num_envs, self.act_dim)
    if actions.shape != shape:
      raise ValueError(f'actions must have shape {shape}, got '
                       f'{actions.shape}.')
    bad = ~np.isfinite(actions).all(axis=1)
    if bad.any():
      raise ValueError(f'actions must be finite; sub-envs {np.flatnonzero(bad)}'
                       f' got {actions[bad]}.')
    return actions

  def step(self, actions):
    """Steps every sub-env.

    Args:
      actions: [num_envs, act_dim] in [-1, 1] (MuJoCo clamps to ctrlrange).

    Returns:
      obs [num_envs, obs_dim] (first observation of a new episode where one
      ended), reward [num_envs], terminated [num_envs] bool (goal reached:
      do not bootstrap), truncated [num_envs] bool (time limit, or a physics
      divergence: bootstrap from `info['final_observation']`), and info with
      `final_observation` [num_envs, obs_dim] (NaN rows where the episode goes
      on), `success` [num_envs], `episode_return` and `episode_length`
      [num_envs] (valid where an episode ended).

    Raises:
      ValueError: for actions of the wrong shape or non-finite values.
    """
    if self._obs is None:
      raise RuntimeError('Call reset() before step().')
    actions = self.check_actions(actions)
    diverged = self._step_physics(actions)
    for i in np.flatnonzero(diverged):
      # As `arm.Physics.step`: warn and end the episode. The buffers keep
      # the pre-step state, so the final observation and the reward are
      # those of that state, as the dm_control env's rollback gives.
      logging.warning('Physics diverged in sub-env %d of %s/%s, ending the '
                      'episode.', i, self.domain_name, self.task_name)

    distance = arm.goal_distance(self._tip, self._goal)
    reward = arm.reward(distance)
    reached = arm.reached(distance) & ~diverged
    obs = self._observe()
    self._steps += 1
    self._returns += reward
    # A divergence ends the episode as a truncation, as in the dm_control env.
    truncated = ((self._steps >= self._step_limit) | diverged) & ~reached
    terminated = reached
    done = terminated | truncated
    info = {
        'final_observation': np.full_like(obs, np.nan),
        'success': reached.copy(),
        'episode_return': self._returns.copy(),
        'episode_length': self._steps.copy(),
    }
    if done.any():
      rows = np.flatnonzero(done)
      info['final_observation'][rows] = obs[rows]
      self.success[rows] = reached[rows]
      for i in rows:
        self._reset_env(i)
      obs[rows] = self._observe(rows)
    self._obs = obs
    return obs.copy(), reward, terminated, truncated, info

  def _step_physics(self, actions):
    """Advances every sub-env by one control step (the hot loop).

    One thread: MuJoCo releases the GIL in `mj_step`, but with two threads
    the hand-offs of the GIL around each sub-env's short step made the batch
    slower, not faster (measured while writing this class; docs/performance.md
    has the simulation's speed). Both cores are better used by two worker processes.

    `mj_step` over the substeps equals dm_control's legacy sequence
    (`mj_step2`, `mj_step`, `mj_step1`): `mj_step1` + `mj_step2` is `mj_step`,
    and the control only enters in `mj_step2`. Only the kinematics are
    refreshed after it, for the fingertip; the next `mj_step` recomputes the
    rest.
    """
    n_sub_steps = self._n_sub_steps
    diverged = np.zeros(self.num_envs, dtype=bool)
    # Locals, not attribute lookups, inside the loop over sub-envs.
    mj_step, mj_kinematics = mujoco.mj_step, mujoco.mj_kinematics
    no_warnings = self._no_warnings
    all_qpos, all_qvel, all_tip = self._qpos, self._qvel, self._tip
    for i, ((m, d, ctrl, qpos, qvel, tip, warnings), action) in enumerate(
        zip(self._views, actions, strict=True)):
      ctrl[:] = action
      mj_step(m, d, n_sub_steps)
      mj_kinematics(m, d)
      # Any MuJoCo warning is what dm_control calls a divergence. (Bytes
      # compare: a fifth of the cost of `ndarray.any()` on the hot path.)
      if warnings.tobytes() != no_warnings:
        diverged[i] = True
      else:
        all_qpos[i] = qpos
        all_qvel[i] = qvel
        all_tip[i] = tip
    return diverged

  # -- mid-job checkpoints ---------------------------------------------------

  def _signature(self):
    """What a state must match to be set here."""
    return {'task': f'{self.domain_name}/{self.task_name}',
            'num_envs': self.num_envs, 'obs_dim': self.obs_dim,
            'step_limit': float(self._step_limit),
            'mj_state_size': int(mujoco.mj_stateSize(self._views[0].model,
                                                     _MJ_STATE))}

  def get_state(self):
    """The whole state the next `step` and resets depend on.

    Per sub-env: MuJoCo's integration state (`mj_getState` with
    `mjSTATE_INTEGRATION`: time, qpos, qvel, warmstart, ctrl, ...), the
    model fields a reset writes (the goal, the insert wall), the task's
    RNG state and its current goal; and the batch's buffers (joints,
    fingertip, goal, step counters, returns, observations, success).

    Returns:
      A tree of numpy arrays and plain Python data (no torch here: to save
      it with `torch.load(weights_only=True)` in mind, pass it through
      `agents.train_state.encode`).
    """
    views = self._views
    physics = np.stack([self._mj_state(v) for v in views])
    return dict(
        self._signature(), format=STATE_FORMAT,
        physics=physics,
        model={f: np.stack([getattr(v.model, f).copy() for v in views])
               for f in _MODEL_FIELDS},
        task_random=[e.task.random.get_state(legacy=False)
                     for e in self._envs],
        task_goal=[None if e.task.goal is None else (
            e.task.goal.name, float(e.task.goal.angle),
            float(e.task.goal.distance)) for e in self._envs],
        buffers={'qpos': self._qpos.copy(), 'qvel': self._qvel.copy(),
                 'tip': self._tip.copy(), 'goal': self._goal.copy(),
                 'steps': self._steps.copy(), 'returns': self._returns.copy(),
                 'obs': None if self._obs is None else self._obs.copy(),
                 'success': self.success.copy()})

  @staticmethod
  def _mj_state(views):
    state = np.empty(mujoco.mj_stateSize(views.model, _MJ_STATE))
    mujoco.mj_getState(views.model, views.data, state, _MJ_STATE)
    return state

  def set_state(self, state):
    """Restores `get_state()`'s tree: the next `step` gives, bit for bit,
    what it would have given in the env that saved it.

    Raises:
      ValueError: one line naming every difference, for a state of another
        task, number of sub-envs, observation size or time limit.
    """
    if not isinstance(state, dict) or state.get('format') != STATE_FORMAT:
      raise ValueError(f'Not a VectorEnv state (format {STATE_FORMAT}).')
    diff = [f'{k} {state.get(k)!r} (this env: {v!r})'
            for k, v in self._signature().items() if state.get(k) != v]
    if diff:
      raise ValueError(f'The VectorEnv state does not fit: '
                       f'{", ".join(diff)}.')
    for i, (views, env) in enumerate(zip(self._views, self._envs,
                                         strict=True)):
      mujoco.mj_setState(views.model, views.data,
                         np.asarray(state['physics'][i], dtype=np.float64),
                         _MJ_STATE)
      for field in _MODEL_FIELDS:
        getattr(views.model, field)[:] = state['model'][field][i]
      env.task.random.set_state(state['task_random'][i])
      goal = state['task_goal'][i]
      env.task.goal = None if goal is None else goals.Goal(*goal)
      # The positions of the restored state, as a step leaves them (for
      # `sub_env` and renderers); `mj_step` recomputes the rest from the
      # state itself.
      mujoco.mj_kinematics(views.model, views.data)
    buffers = state['buffers']
    for name in ('qpos', 'qvel', 'tip', 'goal', 'steps', 'returns'):
      getattr(self, f'_{name}')[:] = buffers[name]
    self.success[:] = buffers['success']
    obs = buffers['obs']
    self._obs = None if obs is None else np.array(obs, dtype=np.float64)

  def sub_env(self, i):
    """The dm_control environment behind sub-env i (to render or inspect).

    Setting its joint state directly is allowed (the next `step` reads it
    back; the goal is read at resets only); stepping or resetting it directly
    desynchronises the VectorEnv.
    """
    return self._envs[i]

  def close(self):
    for env in self._envs:
      env.close()

"""VectorEnv is step for step equal to dm_control envs of the same task."""

import numpy as np
import pytest

import hetero_suite
from hetero_suite import witness

ALL = hetero_suite.ALL_TASKS
_IDS = [f'{d}/{t}' for d, t in ALL]


def _reference_envs(venv, **task_kwargs):
  return [hetero_suite.load(venv.domain_name, venv.task_name,
                            task_kwargs=dict(task_kwargs, random=s))
          for s in venv.env_seeds]


def _drive_and_compare(venv, envs, actions, force_reach_at=None):
  """Steps both with the same actions and asserts exact equality."""
  flat = venv.state_spec.flatten
  obs = venv.reset()
  ref = np.array([flat(e.reset().observation) for e in envs])
  np.testing.assert_array_equal(obs, ref)
  ends = {'terminated': 0, 'truncated': 0}
  for t, action in enumerate(actions):
    if t == force_reach_at:  # Identical states in both: arm 0 on its goal.
      for physics in (envs[0].physics, venv.sub_env(0).physics):
        q = witness.witness_qpos(physics.n_links, physics.goal_position()[:2])
        with physics.reset_context():
          physics.data.qpos[:] = q
    obs, reward, terminated, truncated, info = venv.step(action)
    for i, env in enumerate(envs):
      ts = env.step(action[i])
      np.testing.assert_array_equal(reward[i], ts.reward)
      assert terminated[i] == (ts.last() and ts.discount == 0.0)
      assert truncated[i] == (ts.last() and ts.discount == 1.0)
      if ts.last():
        np.testing.assert_array_equal(info['final_observation'][i],
                                      flat(ts.observation))
        assert info['success'][i] == env.task.success(env.physics)
        ts = env.reset()
        ends['terminated' if terminated[i] else 'truncated'] += 1
      else:
        assert np.isnan(info['final_observation'][i]).all()
      np.testing.assert_array_equal(obs[i], flat(ts.observation))
  return ends


@pytest.mark.parametrize('domain_name,task_name', ALL, ids=_IDS)
def test_equal_to_dm_control(domain_name, task_name):
  # A 0.6 s limit (30 steps) keeps the sweep over ALL_TASKS fast; the
  # paper's tasks run the default limit below.
  kw = {'time_limit': 0.6}
  venv = hetero_suite.VectorEnv(domain_name, task_name, num_envs=3, seed=11,
                                task_kwargs=kw)
  envs = _reference_envs(venv, **kw)
  rng = np.random.RandomState(0)
  actions = rng.uniform(-1, 1, size=(40, 3, venv.act_dim))
  ends = _drive_and_compare(venv, envs, actions, force_reach_at=5)
  assert ends['terminated'] >= 1  # The forced reach at step 5.
  assert ends['truncated'] >= 1   # The time limit of the others.


@pytest.mark.parametrize('domain_name,task_name',
                         hetero_suite.PAPER_TASKS[::3], ids=str)
def test_equal_to_dm_control_default_limit(domain_name, task_name):
  venv = hetero_suite.VectorEnv(domain_name, task_name, num_envs=3, seed=4)
  envs = _reference_envs(venv)
  actions = np.random.RandomState(2).uniform(-1, 1, (105, 3, venv.act_dim))
  ends = _drive_and_compare(venv, envs, actions, force_reach_at=50)
  assert ends['terminated'] >= 1 and ends['truncated'] >= 1


def test_equal_with_velocity_and_time_limit():
  kw = {'include_velocity': True, 'time_limit': 0.5}
  venv = hetero_suite.VectorEnv('insert3', 'random', num_envs=4, seed=2,
                                task_kwargs=kw)
  assert venv.obs_dim == 2 * 3 + 5 + 3
  envs = _reference_envs(venv, **kw)
  actions = np.random.RandomState(1).uniform(-1, 1, size=(60, 4, 3))
  ends = _drive_and_compare(venv, envs, actions)
  assert ends['truncated'] == 8  # 25 steps per episode, 60 steps, 4 envs.


def test_seeds_reproduce_and_differ():
  a = hetero_suite.VectorEnv('reacher3', 'g', 4, seed=5).reset()
  b = hetero_suite.VectorEnv('reacher3', 'g', 4, seed=5).reset()
  c = hetero_suite.VectorEnv('reacher3', 'g', 4, seed=6).reset()
  np.testing.assert_array_equal(a, b)
  assert not np.array_equal(a, c)
  assert len(set(map(tuple, a))) == 4  # Sub-envs start apart.


def test_specs_and_success_flag():
  venv = hetero_suite.VectorEnv('reacher2', 'G1', 2, seed=0)
  assert venv.state_spec.names[:2] == ('joint_cos/0', 'joint_cos/1')
  assert venv.action_spec.names == ('motor/0', 'motor/1')
  venv.reset()
  physics = venv.sub_env(1).physics
  with physics.reset_context():
    physics.data.qpos[:] = 0.0  # On G1's ray: reaches at the next step.
  _, reward, terminated, truncated, info = venv.step(np.zeros((2, 2)))
  np.testing.assert_array_equal(terminated, [False, True])
  np.testing.assert_array_equal(truncated, [False, False])
  np.testing.assert_array_equal(venv.success, [False, True])
  assert info['success'][1] and reward[1] > 0.9
  assert info['episode_length'][1] == 1


def test_divergence_ends_the_episode(caplog):
  venv = hetero_suite.VectorEnv('insert2', 'g', 2, seed=0)
  before = venv.reset()
  venv.sub_env(0).physics.data.qvel[:] = 1e200
  with caplog.at_level('WARNING'):
    obs, _, terminated, truncated, info = venv.step(np.zeros((2, 2)))
  assert truncated[0] and not truncated[1] and not terminated.any()
  np.testing.assert_array_equal(info['final_observation'][0], before[0])
  assert np.isfinite(obs).all()
  assert any('diverged' in r.getMessage() for r in caplog.records)


@pytest.mark.parametrize('actions', [np.zeros((2, 3)), np.zeros((3, 2)),
                                     np.zeros(4)])
def test_bad_action_shape(actions):
  venv = hetero_suite.VectorEnv('reacher2', 'g', 2, seed=0)
  venv.reset()
  with pytest.raises(ValueError, match=r'shape \(2, 2\)'):
    venv.step(actions)


@pytest.mark.parametrize('bad', [np.nan, np.inf])
def test_non_finite_actions(bad):
  venv = hetero_suite.VectorEnv('reacher2', 'g', 2, seed=0)
  venv.reset()
  with pytest.raises(ValueError, match=r'finite; sub-envs \[1\]'):
    venv.step(np.array([[0.0, 0.0], [bad, 0.0]]))


@pytest.mark.parametrize('num_envs', [0, -1, 1.5, True])
def test_bad_num_envs(num_envs):
  with pytest.raises(ValueError, match='num_envs'):
    hetero_suite.VectorEnv('reacher2', 'g', num_envs)


def test_bad_task_and_seed_kwarg():
  with pytest.raises(ValueError, match='nope'):
    hetero_suite.VectorEnv('reacher2', 'nope', 2)
  with pytest.raises(ValueError, match='random'):
    hetero_suite.VectorEnv('reacher2', 'g', 2, task_kwargs={'random': 1})
  with pytest.raises(RuntimeError, match='reset'):
    hetero_suite.VectorEnv('reacher2', 'g', 1).step(np.zeros((1, 2)))


def test_for_seeds_blocks_depend_on_their_seed_alone():
  together = hetero_suite.VectorEnv.for_seeds('reacher2', 'g', [3, 7, 9], 2)
  alone = hetero_suite.VectorEnv.for_seeds('reacher2', 'g', [7], 2)
  assert together.env_seeds[2:4] == alone.env_seeds
  np.testing.assert_array_equal(together.reset()[2:4], alone.reset())
  with pytest.raises(ValueError, match='env_seeds has 1 seeds for 2'):
    hetero_suite.VectorEnv('reacher2', 'g', 2, env_seeds=[1])

"""Invariants of every task in `hetero_suite.ALL_TASKS`, as dm_control's
`suite_test.py` checks its own suite."""

import dm_env
from dm_env import specs
import mujoco
import numpy as np
import pytest

import hetero_suite
from hetero_suite import arm
from hetero_suite import goals
from hetero_suite import witness

ALL = hetero_suite.ALL_TASKS
_IDS = [f'{d}/{t}' for d, t in ALL]


def _n_links(domain_name):
  return hetero_suite.parse_domain(domain_name)[1]


def _uniform_actions(env, seed, num):
  spec = env.action_spec()
  rng = np.random.RandomState(seed)
  return rng.uniform(spec.minimum, spec.maximum, size=(num,) + spec.shape)


def test_paper_tasks_are_listed():
  for task in hetero_suite.PAPER_TASKS:
    assert task in ALL
  assert len(set(ALL)) == len(ALL)
  for domain, tasks in hetero_suite.TASKS_BY_DOMAIN.items():
    assert all((domain, t) in ALL for t in tasks)
  assert sum(map(len, hetero_suite.TASKS_BY_DOMAIN.values())) == len(ALL)


@pytest.mark.parametrize('domain_name,task_name', ALL, ids=_IDS)
def test_spec_conformance_and_table_one_dims(domain_name, task_name):
  n = _n_links(domain_name)
  env = hetero_suite.load(domain_name, task_name, task_kwargs={'random': 0})
  assert isinstance(env, dm_env.Environment)
  action_spec = env.action_spec()
  assert isinstance(action_spec, specs.BoundedArray)
  assert action_spec.shape == (n,)
  np.testing.assert_array_equal(action_spec.minimum, -1.0)
  np.testing.assert_array_equal(action_spec.maximum, 1.0)
  assert hetero_suite.state_spec(env).size == 2 * n + 5  # Table I.
  obs_spec = env.observation_spec()

  time_step = env.reset()
  assert time_step.step_type == dm_env.StepType.FIRST
  assert time_step.reward is None and time_step.discount is None
  saw_last, episode_ends = False, 0
  for action in _uniform_actions(env, 0, 250):
    time_step = env.step(action)
    if saw_last:  # LAST is followed by FIRST.
      assert time_step.step_type == dm_env.StepType.FIRST
      saw_last = False
      continue
    assert time_step.step_type in (dm_env.StepType.MID, dm_env.StepType.LAST)
    assert np.isfinite(time_step.reward)
    assert time_step.discount in (0.0, 1.0)
    for key, value in time_step.observation.items():
      obs_spec[key].validate(value)
    saw_last = time_step.last()
    episode_ends += saw_last
  # 250 steps at 100 or fewer per episode.
  assert episode_ends >= 2


@pytest.mark.parametrize('domain_name,task_name', ALL, ids=_IDS)
def test_determinism_and_resets_differ(domain_name, task_name):
  def rollout(seed):
    env = hetero_suite.load(domain_name, task_name,
                            task_kwargs={'random': seed})
    flat = hetero_suite.state_spec(env).flatten
    out = [flat(env.reset().observation)]
    rewards = []
    for action in _uniform_actions(env, 1, 20):
      ts = env.step(action)
      out.append(flat(ts.observation))
      rewards.append(ts.reward)
    second = flat(env.reset().observation)
    return np.array(out), np.array(rewards), second
  obs_a, rew_a, second_a = rollout(7)
  obs_b, rew_b, _ = rollout(7)
  np.testing.assert_array_equal(obs_a, obs_b)
  np.testing.assert_array_equal(rew_a, rew_b)
  assert not np.array_equal(obs_a[0], second_a)  # Two resets differ.


@pytest.mark.parametrize('domain_name,task_name', ALL, ids=_IDS)
def test_observations_do_not_share_memory(domain_name, task_name):
  env = hetero_suite.load(domain_name, task_name, task_kwargs={'random': 0})
  first = env.reset().observation
  kept = {k: v.copy() for k, v in first.items()}
  second = env.step(np.ones(_n_links(domain_name))).observation
  env.step(-np.ones(_n_links(domain_name)))
  for key in first:
    assert not np.shares_memory(first[key], second[key])
    np.testing.assert_array_equal(first[key], kept[key])


@pytest.mark.parametrize('domain_name,task_name', ALL, ids=_IDS)
def test_every_model_element_is_named(domain_name, task_name):
  model = hetero_suite.load(domain_name, task_name).physics.model
  for obj, count in ((mujoco.mjtObj.mjOBJ_BODY, model.nbody),
                     (mujoco.mjtObj.mjOBJ_GEOM, model.ngeom),
                     (mujoco.mjtObj.mjOBJ_JOINT, model.njnt),
                     (mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu),
                     (mujoco.mjtObj.mjOBJ_CAMERA, model.ncam)):
    start = 1 if obj == mujoco.mjtObj.mjOBJ_BODY else 0  # Body 0 is world.
    for i in range(start, count):
      assert mujoco.mj_id2name(model.ptr, obj, i), (obj, i)
  assert model.ncam >= 2


def _check_witness(env, n_links, goal_xy):
  qpos = witness.witness_qpos(n_links, goal_xy)
  assert qpos is not None
  physics = env.physics
  physics.set_goal(goal_xy)
  with physics.reset_context():
    physics.data.qpos[:] = qpos
  assert physics.fingertip_to_goal_distance() < arm.GOAL_RADIUS
  assert physics.arm_wall_contacts() == 0
  assert env.task.success(physics)


@pytest.mark.parametrize('domain_name,task_name', ALL, ids=_IDS)
def test_witness_solves_the_task(domain_name, task_name):
  n = _n_links(domain_name)
  env = hetero_suite.load(domain_name, task_name, task_kwargs={'random': 3})
  for _ in range(3):  # `random` draws a new goal per episode.
    env.reset()
    goal = env.task.goal
    if domain_name.startswith('insert'):
      env.physics.set_wall_angle(goal.angle)
    _check_witness(env, n, goal.xy)


def test_insert_wall_blocks_a_straight_arm_off_the_slot():
  env = hetero_suite.load('insert3', 'g')
  env.reset()
  with env.physics.reset_context():
    env.physics.data.qpos[:] = [0.3, 0.0, 0.0]  # 17 degrees off the ray.
  assert env.physics.arm_wall_contacts() > 0


def test_insert_initial_arm_never_touches_the_wall():
  env = hetero_suite.load('insert1', 'random', task_kwargs={'random': 0})
  for _ in range(30):
    env.reset()
    assert env.physics.arm_wall_contacts() == 0


def test_same_goal_positions_across_domains_and_n():
  def goal(domain, task):
    env = hetero_suite.load(domain, task)
    env.reset()
    return env.physics.goal_position()
  np.testing.assert_allclose(goal('insert4', 'g'), goal('reacher2', 'G1'))
  for task in goals.FIXED_GOALS:
    reference = goal('reacher2', task)
    for domain in ('reacher1', 'reacher7', 'insert3', 'insert10'):
      np.testing.assert_allclose(goal(domain, task), reference)
  angle = {t: goals.FIXED_GOALS[t].angle for t in ('G1', 'G4', 'g_prime')}
  assert angle['G4'] < angle['g_prime'] < angle['G1']


def test_links_are_equal_and_reach_is_the_same_for_every_n():
  for n in range(arm.MIN_LINKS, arm.MAX_LINKS + 1):
    env = hetero_suite.load(f'reacher{n}', 'G1')
    with env.physics.reset_context():
      env.physics.data.qpos[:] = 0.0
    np.testing.assert_allclose(
        np.linalg.norm(env.physics.fingertip_position()[:2]), arm.REACH)
    np.testing.assert_allclose(
        witness.fingertip_xy(np.zeros(n)), [arm.REACH, 0.0])


def test_observation_layout_matches_the_physics():
  env = hetero_suite.load('reacher3', 'g_prime', task_kwargs={'random': 2})
  obs = env.reset().observation
  q = env.physics.joint_angles()
  np.testing.assert_allclose(obs['joint_cos'], np.cos(q))
  np.testing.assert_allclose(obs['joint_sin'], np.sin(q))
  np.testing.assert_allclose(obs['goal'], goals.FIXED_GOALS['g_prime'].xy)
  tip = np.append(witness.fingertip_xy(q), arm.ARM_Z)
  goal = np.append(goals.FIXED_GOALS['g_prime'].xy, arm.ARM_Z)
  np.testing.assert_allclose(obs['to_goal'], tip - goal, atol=1e-12)


def test_include_velocity_adds_n_dims():
  env = hetero_suite.load('insert4', 'g',
                          task_kwargs={'include_velocity': True})
  spec = hetero_suite.state_spec(env)
  assert spec.size == 2 * 4 + 5 + 4
  assert spec.names[-4:] == tuple(f'joint_vel/{i}' for i in range(4))
  env.reset()
  obs = env.step(np.ones(4)).observation
  np.testing.assert_allclose(obs['joint_vel'], env.physics.data.qvel)


def test_reward_and_termination_hand_worked():
  # -d / reach, +1 inside the goal radius (0.02).
  np.testing.assert_allclose(arm.reward(0.1), -0.5)
  np.testing.assert_allclose(arm.reward(0.01), -0.05 + 1.0)
  np.testing.assert_allclose(arm.reward(np.array([0.2, 0.0])), [-1.0, 1.0])
  assert np.isnan(arm.termination_discount(0.03))
  assert arm.termination_discount(0.019) == 0.0


def test_reaching_terminates_with_discount_zero_and_time_limit_truncates():
  env = hetero_suite.load('reacher2', 'G1', task_kwargs={'random': 0})
  env.reset()
  # Put the tip inside the goal: a straight arm points at G1.
  with env.physics.reset_context():
    env.physics.data.qpos[:] = [0.0, 0.0]
  ts = env.step(np.zeros(2))
  assert ts.last() and ts.discount == 0.0
  np.testing.assert_allclose(ts.reward,
                             arm.reward(env.physics.fingertip_to_goal_distance()))
  assert ts.reward > 0.9 and env.task.success(env.physics)

  env = hetero_suite.load('reacher2', 'G3', task_kwargs={'random': 0})
  env.reset()
  steps = 0
  while True:
    with env.physics.reset_context():  # Hold the arm far from G3.
      env.physics.data.qpos[:] = [0.0, 0.0]
    ts = env.step(np.zeros(2))
    steps += 1
    if ts.last():
      break
  assert steps == round(arm.DEFAULT_TIME_LIMIT / arm.CONTROL_TIMESTEP) == 100
  assert ts.discount == 1.0 and not env.task.success(env.physics)


def test_divergence_ends_the_episode_with_a_warning(caplog):
  env = hetero_suite.load('insert2', 'g', task_kwargs={'random': 0})
  obs0 = env.reset().observation
  env.physics.data.qvel[:] = 1e200
  env.physics.data.qacc_warmstart[:] = np.nan
  with caplog.at_level('WARNING'):
    ts = env.step(np.zeros(2))
  assert ts.last() and ts.discount == 1.0  # A truncation.
  assert any('diverged' in r.getMessage() for r in caplog.records)
  for key in obs0:
    assert np.all(np.isfinite(ts.observation[key]))
  assert env.step(np.zeros(2)).first()  # The run goes on.


def test_visualize_reward_flag_is_passed():
  assert hetero_suite.load('reacher2', 'g', visualize_reward=True
                           ).task.visualize_reward

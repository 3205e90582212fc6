"""Bad input gets a ValueError naming the offending value and the choices."""

import numpy as np
import pytest

import hetero_suite


@pytest.mark.parametrize('name', ['reacher0', 'reacher-3', 'nope4', 'reacher',
                                  'insert11', 'reacher02', 'Reacher2', '', 3])
def test_bad_domain_names(name):
  with pytest.raises(ValueError, match='valid domains') as err:
    hetero_suite.load(name, 'g')
  assert repr(name) in str(err.value)


def test_bad_task_name_lists_valid_tasks():
  with pytest.raises(ValueError, match="'G5'.*G1, G2, G3, G4, g, g_prime"):
    hetero_suite.load('reacher2', 'G5')


def test_any_n_and_goal_builds_even_if_not_listed():
  assert ('reacher1', 'random') not in hetero_suite.ALL_TASKS
  env = hetero_suite.load('reacher1', 'random', task_kwargs={'random': 0})
  env.reset()
  env.step(np.zeros(1))


@pytest.mark.parametrize('action', [np.zeros(3), np.zeros((2, 2)), 0.0,
                                    np.zeros(5)])
def test_wrong_action_shape(action):
  env = hetero_suite.load('insert4', 'g')
  env.reset()
  with pytest.raises(ValueError, match=r'shape \(4,\)'):
    env.step(action)


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_non_finite_action(bad):
  env = hetero_suite.load('reacher3', 'g')
  env.reset()
  with pytest.raises(ValueError, match='finite'):
    env.step(np.array([0.0, bad, 0.0]))


def test_load_domain_slash_task_shorthand():
  env = hetero_suite.load('insert4/g', task_kwargs={'random': 0})
  reference = hetero_suite.load('insert4', 'g', task_kwargs={'random': 0})
  assert env.observation_spec() == reference.observation_spec()
  assert env.action_spec() == reference.action_spec()
  observation, expected = env.reset().observation, reference.reset().observation
  assert observation.keys() == expected.keys()
  for key in expected:
    np.testing.assert_array_equal(observation[key], expected[key])


def test_load_without_task_says_what_to_give():
  with pytest.raises(ValueError, match='task') as err:
    hetero_suite.load('insert4')
  message = str(err.value)
  assert "load('insert4', 'g')" in message and "load('insert4/g')" in message
  assert 'valid tasks: G1, G2, G3, G4, g, g_prime, random' in message


def test_load_shorthand_and_task_name_both_given():
  with pytest.raises(ValueError, match="give one, e.g. load"):
    hetero_suite.load('insert4/g', 'g')


def test_load_shorthand_bad_parts():
  with pytest.raises(ValueError, match="'nope4'.*valid domains"):
    hetero_suite.load('nope4/g')
  with pytest.raises(ValueError, match="'G9'.*valid tasks"):
    hetero_suite.load('reacher2/G9')


def test_task_kwargs_typo_lists_valid_keys():
  with pytest.raises(ValueError, match="'time_limt'") as err:
    hetero_suite.load('insert4', 'g', task_kwargs={'time_limt': 5})
  assert 'valid keys: include_velocity, random, time_limit' in str(err.value)
  with pytest.raises(ValueError, match='number of links is in the domain'):
    hetero_suite.load('insert4', 'g', task_kwargs={'n_links': 3})
  with pytest.raises(ValueError, match='must be a dict'):
    hetero_suite.load('insert4', 'g', task_kwargs=['time_limit'])


def test_environment_kwargs_typo_lists_valid_keys():
  with pytest.raises(ValueError, match="'flat_obs'.*control_timestep") as err:
    hetero_suite.load('reacher2', 'g', environment_kwargs={'flat_obs': True})
  assert 'time_limit' not in str(err.value)
  with pytest.raises(ValueError, match='time_limit goes in task_kwargs'):
    hetero_suite.load('reacher2', 'g', environment_kwargs={'time_limit': 1})
  env = hetero_suite.load('reacher2/g', task_kwargs={'time_limit': 1},
                          environment_kwargs={'flat_observation': True})
  assert list(env.observation_spec()) == ['observations']

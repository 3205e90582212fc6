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

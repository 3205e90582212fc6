"""The Gymnasium bridge (skipped when the `gym` extra is not installed)."""

import numpy as np
import pytest

import hetero_suite
from hetero_suite import gym_compat

pytest.importorskip('shimmy')


def test_box_observation_in_state_spec_order():
  env = gym_compat.make('insert4', 'g')
  dm = hetero_suite.load('insert4', 'g')
  assert env.observation_space.shape == (13,)
  assert env.action_space.shape == (4,)
  assert env.unwrapped.observation_space is not None
  obs, _ = env.reset(seed=3)
  spec = hetero_suite.state_spec(dm)
  assert env.state_spec.names == spec.names
  np.testing.assert_allclose(obs[spec.names.index('goal/x')], 0.19)


def test_seeded_reset_is_deterministic_and_termination_maps():
  env = gym_compat.make('reacher2', 'G1')
  first, _ = env.reset(seed=5)
  again, _ = env.reset(seed=5)
  np.testing.assert_array_equal(first, again)
  # Straight arm on G1's ray: the first step reaches the goal.
  physics = env.unwrapped._env.physics  # pylint: disable=protected-access
  with physics.reset_context():
    physics.data.qpos[:] = 0.0
  _, reward, terminated, truncated, info = env.step(np.zeros(2))
  assert terminated and not truncated and info['is_success']
  assert reward > 0.9

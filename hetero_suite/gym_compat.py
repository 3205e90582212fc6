"""Gymnasium bridge for SB3, CleanRL and other Gymnasium users.

```python
from hetero_suite import gym_compat
env = gym_compat.make('insert4', 'g')   # gymnasium.Env, Box observations
obs, info = env.reset(seed=0)
```

It wraps `hetero_suite.load` with shimmy's `DmControlCompatibilityV0` (the
ecosystem's usual dm_control bridge, which maps discount 0 to `terminated` and
a time-limit end to `truncated`), then flattens the observation in the order
of `hetero_suite.state_spec` (shimmy's Dict space sorts keys by name, which
would reorder the dims). `info['is_success']` on the last step says whether
the goal was reached, as SB3's success buffer expects. Needs the `gym` extra:
`pip install -e '.[gym]'`.
"""

import numpy as np

import hetero_suite


def make(domain_name, task_name, task_kwargs=None, environment_kwargs=None,
         render_mode=None):
  """Returns a `gymnasium.Env` for any suite task.

  Args:
    domain_name: as `hetero_suite.load`.
    task_name: as `hetero_suite.load`.
    task_kwargs: as `hetero_suite.load`.
    environment_kwargs: as `hetero_suite.load`.
    render_mode: None, `rgb_array` or any mode shimmy supports.

  Raises:
    ImportError: if shimmy or gymnasium is not installed.
    ValueError: for an unknown domain or task.
  """
  try:
    import gymnasium  # pylint: disable=import-outside-toplevel
    from shimmy import DmControlCompatibilityV0  # pylint: disable=import-outside-toplevel
  except ImportError as err:
    raise ImportError(
        'The Gymnasium bridge needs shimmy and gymnasium: '
        "pip install -e '.[gym]'") from err

  dm_env = hetero_suite.load(domain_name, task_name, task_kwargs,
                             environment_kwargs)
  spec = hetero_suite.state_spec(dm_env)

  class _Flat(gymnasium.ObservationWrapper):
    """Flattens observations in `state_spec` order; adds `is_success`."""

    def __init__(self, env):
      super().__init__(env)
      self.state_spec = spec
      self.observation_space = gymnasium.spaces.Box(
          -np.inf, np.inf, shape=(spec.size,), dtype=np.float64)

    def observation(self, observation):
      return spec.flatten(observation)

    def step(self, action):
      obs, reward, terminated, truncated, info = super().step(action)
      if terminated or truncated:
        info['is_success'] = bool(dm_env.task.success(dm_env.physics))
      return obs, reward, terminated, truncated, info

  return _Flat(DmControlCompatibilityV0(dm_env, render_mode=render_mode))

"""Input checks shared by the suite, the agents and the launcher."""

import numpy as np


def check_integer(name, value, minimum=1):
  """Raises ValueError unless `value` is an integer >= `minimum`.

  Booleans are refused although Python counts them as ints: `True` for a
  count is a typo, not a 1.

  Args:
    name: how the message names the value, e.g. `PPOConfig.num_envs`.
    value: the value to check.
    minimum: the least valid value.
  """
  if (not isinstance(value, (int, np.integer))
      or isinstance(value, (bool, np.bool_)) or value < minimum):
    raise ValueError(f'{name} must be an integer >= {minimum}, got {value!r}.')

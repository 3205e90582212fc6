"""Agents for hetero-suite: a small interface, PPO, and a registry.

```python
import agents
agent = agents.make('ppo', task_info, seeds=range(20))
```

The paper's adaptive transfer agent (`apgt_*`, issue #6) and PTF (`ptf`,
issue #7) register here once they land.
"""

from agents import core
from agents.core import Agent
from agents.core import TaskInfo
from agents.core import Transition
from agents.core import make
from agents.core import register
from agents.core import registered_names
from agents.core import resolve
from agents.ppo import PPO
from agents.ppo import PPOConfig


def _ppo_factory(task, seeds, config=None, **kwargs):
  """Registry entry: `config` is a PPOConfig or a mapping of its fields."""
  return PPO(task, seeds, config, **kwargs)


register('ppo', _ppo_factory)

__all__ = ['Agent', 'PPO', 'PPOConfig', 'TaskInfo', 'Transition', 'core',
           'make', 'register', 'registered_names', 'resolve']

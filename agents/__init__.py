"""Agents for hetero-suite: a small interface, PPO, and a registry.

```python
import agents
agent = agents.make('ppo', task_info, seeds=range(20))
```

Registered: `ppo`; `apgt`, the paper's adaptive policy-gradient transfer
agent (its config names `apgt_a0.5` etc. set alpha); `ptf`, the PTF
baseline.
"""

from agents import core
from agents.core import Agent
from agents.core import TaskInfo
from agents.core import Transition
from agents.core import make
from agents.core import register
from agents.core import registered_names
from agents.core import resolve
from agents.apgt import APGT
from agents.apgt import APGTOptions
from agents.ppo import PPO
from agents.ppo import PPOConfig
from agents.ptf import PTF
from agents.ptf import PTFOptions


def _ppo_factory(task, seeds, config=None, **kwargs):
  """Registry entry: `config` is a PPOConfig or a mapping of its fields."""
  return PPO(task, seeds, config, **kwargs)


def _apgt_factory(task, seeds, config=None, sources=(), options=None,
                  alpha=None):
  """Registry entry: `sources` are (source_id, checkpoint path) pairs."""
  return APGT(task, seeds, config, sources, options, alpha)


def _ptf_factory(task, seeds, config=None, sources=(), options=None):
  """Registry entry: `sources` are (source_id, checkpoint path) pairs."""
  return PTF(task, seeds, config, sources, options)


register('ppo', _ppo_factory)
register('apgt', _apgt_factory)
register('ptf', _ptf_factory)

__all__ = ['APGT', 'APGTOptions', 'Agent', 'PPO', 'PPOConfig', 'PTF', 'PTFOptions', 'TaskInfo', 'Transition', 'core',
           'make', 'register', 'registered_names', 'resolve']

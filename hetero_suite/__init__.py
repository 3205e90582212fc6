"""hetero_suite: N-link reacher and insert tasks for heterogeneous transfer RL.

```python
import hetero_suite
env = hetero_suite.load('insert4', 'g')       # a dm_env.Environment
spec = hetero_suite.state_spec(env)           # named state dims
idx = hetero_suite.correspondence(
    hetero_suite.state_spec(hetero_suite.load('reacher2', 'G1')), spec)
```

A domain name is the domain and its number of links (`reacher1` ...
`reacher10`, `insert1` ... `insert10`); a task name is a goal (`G1`-`G4`, `g`,
`g_prime`, `random`).
"""

import importlib

# First: importing it picks a headless GL backend before dm_control, which
# reads MUJOCO_GL when it is first imported, is loaded (by any module of the
# package: this runs before each).
from hetero_suite import headless  # noqa: F401  pylint: disable=unused-import

__all__ = [
    'ALL_TASKS', 'DOMAINS', 'PAPER_TASKS', 'StateSpec', 'TASKS_BY_DOMAIN',
    'VectorEnv',
    'action_spec', 'correspondence', 'load', 'parse_domain', 'state_spec',
]

# The names above come from `hetero_suite.registry` on first use (PEP 562):
# it loads dm_control and MuJoCo, about a second that `import
# hetero_suite.atomic` (the scoring commands) or `hetero_suite.goals` need
# not pay. The modules the package used to import eagerly are attributes
# still, each imported when first asked for.
_MODULES = ('arm', 'goals', 'insert', 'reacher', 'specs', 'vector', 'witness')


def __getattr__(name):
  if name in _MODULES:
    # `from hetero_suite import goals` asks too: this imports goals alone.
    return importlib.import_module(f'{__name__}.{name}')
  if name not in __all__:
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
  registry = importlib.import_module(f'{__name__}.registry')
  globals().update({n: getattr(registry, n) for n in __all__})
  return globals()[name]


def __dir__():
  return sorted(set(globals()) | set(__all__) | set(_MODULES))

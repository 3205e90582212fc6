"""Agents for hetero-suite: a small interface, PPO, and a registry.

```python
import agents
agent = agents.make('ppo', task_info, seeds=range(20))
```

Registered: `ppo`; `apgt`, the paper's adaptive policy-gradient transfer
agent (its config names `apgt_a0.5` etc. set alpha); `ptf`, the PTF
baseline; and four baseline transfer methods (docs/agents.md): `finetune`
(start from a source by weight surgery, then PPO), `kickstart` (a decaying
pull toward a source's mean), `source_policy` (a source's policy, zero-shot,
no learning), `distill` (a fixed-weight distillation from a source) and
`shaping` (potential-based reward shaping by a source's critic); and the
modular family (`agents.modular`): `modular_finetune` and
`modular_zeroshot`, a network over the arm's links pretrained on the
sources, and `modular_critic`, a fresh actor over its critic and normaliser
(method names `modular_finetune_smp` etc. pick the architecture),
while `ppo_smp` and `ppo_transformer` are PPO with that architecture.

Importing `agents` sets torch to one intra-op thread: these small batched
networks run fastest so (`benchmarks/threads.py`, docs/performance.md). Set the
environment variable HETERO_SUITE_TORCH_THREADS to another number before
the import, to 0 to keep torch's default, or call `torch.set_num_threads`
after it.
"""

import os

import torch

THREADS_ENV = 'HETERO_SUITE_TORCH_THREADS'


def _set_default_threads():
  value = os.environ.get(THREADS_ENV, '1')
  try:
    threads = int(value)
  except ValueError:
    raise ValueError(f'{THREADS_ENV} must be an integer (0: torch\'s '
                     f'default), got {value!r}.') from None
  if threads < 0:
    raise ValueError(f'{THREADS_ENV} must be >= 0, got {threads}.')
  if threads:
    torch.set_num_threads(threads)


_set_default_threads()

# pylint: disable=wrong-import-position
from agents import core  # noqa: E402
from agents.core import Agent  # noqa: E402
from agents.core import TaskInfo  # noqa: E402
from agents.core import Transition  # noqa: E402
from agents.core import make  # noqa: E402
from agents.core import register  # noqa: E402
from agents.core import registered_names  # noqa: E402
from agents.core import resolve  # noqa: E402
from agents.apgt import APGT  # noqa: E402
from agents.apgt import APGTOptions  # noqa: E402
from agents.distill import Distill  # noqa: E402
from agents.distill import DistillOptions  # noqa: E402
from agents.finetune import Finetune  # noqa: E402
from agents.finetune import FinetuneOptions  # noqa: E402
from agents.kickstart import Kickstart  # noqa: E402
from agents.kickstart import KickstartOptions  # noqa: E402
from agents.modular.agent import ModularCritic  # noqa: E402
from agents.modular.agent import ModularFinetune  # noqa: E402
from agents.modular.agent import ModularOptions  # noqa: E402
from agents.modular.agent import ModularZeroShot  # noqa: E402
from agents.ppo import PPO  # noqa: E402
from agents.ppo import PPOConfig  # noqa: E402
from agents.ptf import PTF  # noqa: E402
from agents.ptf import PTFOptions  # noqa: E402
from agents.shaping import Shaping  # noqa: E402
from agents.shaping import ShapingOptions  # noqa: E402
from agents.source_policy import SourcePolicy  # noqa: E402
from agents.source_policy import SourcePolicyOptions  # noqa: E402


def _ppo_factory(task, seeds, config=None, architecture=None):
  """Registry entry: `config` is a PPOConfig or a mapping of its fields;
  `architecture` (`ppo_smp`'s) replaces its `architecture`."""
  if architecture is not None:
    config = PPOConfig.from_any(config, architecture=architecture)
  return PPO(task, seeds, config)


def _apgt_factory(task, seeds, config=None, sources=(), options=None,
                  alpha=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return APGT(task, seeds, config, sources, options, alpha)


def _ptf_factory(task, seeds, config=None, sources=(), options=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return PTF(task, seeds, config, sources, options)


def _finetune_factory(task, seeds, config=None, sources=(), options=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return Finetune(task, seeds, config, sources, options)


def _kickstart_factory(task, seeds, config=None, sources=(), options=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return Kickstart(task, seeds, config, sources, options)


def _source_policy_factory(task, seeds, config=None, sources=(),
                           options=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return SourcePolicy(task, seeds, config, sources, options)


def _distill_factory(task, seeds, config=None, sources=(), options=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return Distill(task, seeds, config, sources, options)


def _shaping_factory(task, seeds, config=None, sources=(), options=None):
  """Registry entry: `sources` are SourceModels or (id, path) pairs."""
  return Shaping(task, seeds, config, sources, options)


def _modular_finetune_factory(task, seeds, config=None, sources=(),
                              options=None, architecture='smp',
                              pretrained_dir=''):
  """Registry entry: PPO from the pretrained modular network."""
  return ModularFinetune(task, seeds, config, sources, options, architecture,
                         pretrained_dir)


def _modular_critic_factory(task, seeds, config=None, sources=(),
                            options=None, architecture='smp',
                            pretrained_dir=''):
  """Registry entry: a fresh actor over the pretrained critic and
  normaliser."""
  return ModularCritic(task, seeds, config, sources, options, architecture,
                       pretrained_dir)


def _modular_zeroshot_factory(task, seeds, config=None, sources=(),
                              options=None, architecture='smp',
                              pretrained_dir=''):
  """Registry entry: the pretrained modular network, zero-shot."""
  return ModularZeroShot(task, seeds, config, sources, options, architecture,
                         pretrained_dir)


register('ppo', _ppo_factory)
register('apgt', _apgt_factory)
register('ptf', _ptf_factory)
register('finetune', _finetune_factory)
register('kickstart', _kickstart_factory)
register('source_policy', _source_policy_factory)
register('distill', _distill_factory)
register('shaping', _shaping_factory)
register('modular_finetune', _modular_finetune_factory)
register('modular_critic', _modular_critic_factory)
register('modular_zeroshot', _modular_zeroshot_factory)

__all__ = ['APGT', 'APGTOptions', 'Agent', 'Distill', 'DistillOptions',
           'Finetune', 'FinetuneOptions', 'Kickstart', 'KickstartOptions',
           'ModularFinetune', 'ModularOptions', 'ModularZeroShot',
           'PPO', 'PPOConfig', 'PTF', 'PTFOptions', 'Shaping', 'ShapingOptions',
           'SourcePolicy',
           'SourcePolicyOptions', 'TaskInfo', 'Transition', 'core', 'make',
           'register', 'registered_names', 'resolve']

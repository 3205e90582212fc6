"""What a run's bits depend on besides its code, config and seeds: the machine.

Float32 kernels are picked per CPU instruction set (torch dispatches to its
AVX2 or AVX-512 builds of a kernel, which sum in other orders), and training
amplifies a last-bit difference into other episodes, so a run reproduces
bit for bit only on the same CPU capability and the same torch, numpy,
MuJoCo and dm_control. Every job record holds `info()`; `launch.reproduce`
compares them (`differences`) to decide whether to judge a rerun bit for bit
or statistically.
"""

import functools
import importlib.metadata
import platform

import mujoco
import numpy as np
import torch

UNKNOWN = 'unknown'
# The keys a run's bits depend on, with the names they are printed by. The
# CPU model is recorded (two AVX2 chips dispatch the same kernels, yet it is
# what a reader recognises) but not judged: the capability is what picks
# the kernels.
JUDGED = (('cpu_capability', 'cpu capability'), ('torch', 'torch'),
          ('numpy', 'numpy'), ('mujoco', 'mujoco'),
          ('dm_control', 'dm_control'))


def cpu_model(cpuinfo='/proc/cpuinfo'):
  """The CPU's model name ('AMD EPYC'), from /proc/cpuinfo on Linux, else
  `platform.processor()`, else 'unknown'."""
  try:
    with open(cpuinfo) as f:
      for line in f:
        if line.startswith('model name') and ':' in line:
          return line.split(':', 1)[1].strip() or UNKNOWN
  except OSError:
    pass
  return platform.processor() or UNKNOWN


def _version(distribution):
  try:
    return importlib.metadata.version(distribution)
  except importlib.metadata.PackageNotFoundError:
    return UNKNOWN


@functools.lru_cache(maxsize=1)
def info():
  """{'cpu', 'cpu_capability', 'torch', 'numpy', 'mujoco', 'dm_control'} of
  this process: the CPU model, the instruction set torch dispatches its
  kernels to ('AVX2', 'AVX512', ...) and the versions."""
  capability = getattr(torch.backends.cpu, 'get_cpu_capability', None)
  return {
      'cpu': cpu_model(),
      'cpu_capability': capability() if capability else UNKNOWN,
      'torch': torch.__version__,
      'numpy': np.__version__,
      'mujoco': mujoco.__version__,
      'dm_control': _version('dm-control'),
  }


def known(machines):
  """The one machine of an entry's `machines`, or None where it cannot be
  told: none recorded (a report made before they were), a record without
  one (null), several machines, or a judged key 'unknown'."""
  if not machines or len(machines) != 1 or not machines[0]:
    return None
  machine = machines[0]
  if any(machine.get(key, UNKNOWN) == UNKNOWN for key, _ in JUDGED):
    return None
  return machine


def differences(reference, rerun):
  """What differs between two entries' `machines` that a run's bits depend
  on, one phrase each ('cpu capability AVX512 vs AVX2', reference first);
  [] where both are known and agree.

  A side that cannot be told (`known`) is itself the difference.
  """
  out = []
  for name, machines in (('the reference', reference), ('the rerun', rerun)):
    if known(machines) is None:
      if not machines:
        out.append(f'{name} records no machine')
      elif len(machines) > 1:
        out.append(f'{name} ran on {len(machines)} machines')
      else:
        out.append(f'{name}\'s machine is not fully known')
  if out:
    return out
  a, b = known(reference), known(rerun)
  return [f'{label} {a[key]} vs {b[key]}' for key, label in JUDGED
          if a[key] != b[key]]

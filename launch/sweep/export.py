"""Exports a sweep's PPO runs as source models, and guards what it replaces.

With `config.export_sources`, a sweep saves each target's best PPO run (by
deterministic success on fresh episodes, `agents.evaluate`) as a source
model into `config.export_sources_to` (default `<workdir>/sources`), with
an index `sources.json` of every model's measured success and the command
that trained it. This is how `configs/sources.py` makes the shipped models.
"""

import glob
import json
import os

import numpy as np

import baselines
from hetero_suite import atomic


def _inside(path, directory):
  path, directory = os.path.realpath(path), os.path.realpath(directory)
  return os.path.commonpath([path, directory]) == directory


def export_dir(config, workdir):
  """Where a sweep exports its source models (None: no export)."""
  if not config.export_sources:
    return None
  return config.export_sources_to or os.path.join(workdir, 'sources')


def check_export(experiment, workdir, overwrite):
  """Refuses, before training, an export that would replace a model outside
  the workdir (e.g. the shipped `baselines/sources/`) unless `overwrite`.

  Raises:
    ValueError: naming the files and the flag that allows it.
  """
  out = export_dir(experiment.config, workdir)
  if out is None:
    return
  if 'ppo' not in [m.name for m in experiment.methods]:
    raise ValueError('export_sources exports PPO runs, but methods has no '
                     'ppo; add it or set --config.export_sources=False.')
  if overwrite or _inside(out, workdir):
    return
  existing = [baselines.source_path(t, out) for t in experiment.targets
              if os.path.exists(baselines.source_path(t, out))]
  if existing:
    raise ValueError(
        f'Exporting sources would overwrite {", ".join(existing)}; pass '
        '--overwrite to replace them, or export elsewhere '
        '(--config.export_sources_to).')


def export_sources(workdir, experiment, out_dir, command):
  """Saves each target's best PPO run as a source model into `out_dir`.

  `command` (the command line that trained them) goes into
  `out_dir/sources.json` with every model's measured success.

  Raises:
    ValueError: for a target with no PPO checkpoint in `workdir`.
  """
  from agents.evaluate import evaluate, load_policy  # pylint: disable=import-outside-toplevel
  os.makedirs(out_dir, exist_ok=True)
  index_path = os.path.join(out_dir, 'sources.json')
  index = {}
  if os.path.exists(index_path):
    with open(index_path) as f:
      index = {r['task']: r for r in json.load(f)['sources']}
  for target in experiment.targets:
    best = None
    for path in sorted(glob.glob(os.path.join(
        workdir, 'checkpoints', target.replace('/', '_') + '__ppo__*.pt'))):
      agent, _ = load_policy(path)
      success, returns = evaluate(agent, target,
                                  time_limit=experiment.config.time_limit)
      k = int(np.argmax(success + 1e-6 * returns))
      if best is None or (success[k], returns[k]) > best[:2]:
        best = (success[k], returns[k], agent, k)
    if best is None:
      raise ValueError(f'No PPO checkpoint of {target} in {workdir}.')
    success, returns, agent, k = best
    file_name = target.replace('/', '_') + '.pt'
    agent.save(os.path.join(out_dir, file_name), seed_indices=[k])
    index[target] = {'task': target, 'file': file_name,
                     'seed': agent.seeds[k], 'eval_success': float(success),
                     'eval_return': float(returns),
                     'episodes': experiment.config.episodes,
                     'time_limit': experiment.config.time_limit}
    print(f'source {target}: seed {agent.seeds[k]}, deterministic success '
          f'{success:.2f} -> {os.path.join(out_dir, file_name)}')
  with atomic.atomic_open(index_path, 'w') as f:
    json.dump({'command': command,
               'sources': [index[t] for t in sorted(index)]}, f, indent=1)

"""Pretrains a modular policy on a tier's source models (distillation).

    python -m launch.pretrain --architecture=smp --tier=paper \
        --out=baselines/modular

Route (a) of the modular family (`agents.modular.pretrain`, the default
`--route=distill`): each source
model of the tier (the paper tier's reacher2 G1-G4, or the ladder's eight)
acts on its own task, and one SMP or transformer network learns to give its
executed mean and its critic's value there. The model goes to
`OUT/<tier>_<architecture>.pt` (`custom-<hash of the sources>_...` for another
sources set), and `OUT/models.json` records its SHA-256,
the sources it was trained on (with their files' SHA-256), the budget, the
command, and its deterministic success on each of those tasks (100 fresh
episodes, `agents.evaluate`). The modular methods find it there by their
experiment's sources (`modular_finetune_smp` etc.).

Route (b), `--route=ppo` (SMP's own): the network trained by PPO on the
sources' tasks themselves, round-robin, `--rounds` updates per task
(`pretrain.multi_morphology_ppo`), written as
`OUT/<tier>_<architecture>_ppo.pt`; a modular method uses it when
`--config.modular.pretrained` names it.
"""

import hashlib
import json
import os
import sys
import time

from absl import app
from absl import flags

os.environ.setdefault('MUJOCO_GL', 'egl')

# pylint: disable=wrong-import-position
import numpy as np  # noqa: E402

import agents  # noqa: E402
import baselines  # noqa: E402
import hetero_suite  # noqa: E402
from agents.evaluate import evaluate  # noqa: E402
from agents.modular import links  # noqa: E402
from agents.modular import pretrain  # noqa: E402
from agents.sources import SourceModel  # noqa: E402
from agents.sources import file_sha256  # noqa: E402
from configs import base  # noqa: E402
from hetero_suite import atomic  # noqa: E402
from launch.sweep import jobs  # noqa: E402
from launch.sweep import machine as machine_lib  # noqa: E402
from launch.scoring import shipped  # noqa: E402
# pylint: enable=wrong-import-position

TIERS = {'paper': base.SOURCES,
         'ladder': base.SOURCES + ',' + base.LADDER_SOURCES}

_ARCH = flags.DEFINE_enum('architecture', 'smp', ('smp', 'transformer'),
                          'The modular architecture.')
_ROUTE = flags.DEFINE_enum(
    'route', 'distill', ('distill', 'ppo'), "distill: the source models' "
    "policies and critics (route (a)); ppo: PPO on the sources' tasks "
    'themselves, round-robin (route (b)).')
_ROUNDS = flags.DEFINE_integer(
    'rounds', 100, "Route (b)'s rounds of one PPO update per task (100: "
    "about the 1000 episodes each source model was trained for).")
_TIER = flags.DEFINE_string(
    'tier', 'paper', 'Whose sources: paper (reacher2 G1-G4) or ladder (those '
    'and insert3/insert4 on g and g\'); ignored where --sources is given.')
_SOURCES = flags.DEFINE_list('sources', [], 'Source task ids (default: the '
                             "tier's).")
_SOURCES_DIR = flags.DEFINE_string(
    'sources_dir', '', 'The source models\' directory; empty: the shipped set '
    'every protocol transfers from (baselines/sources/).')
_OUT = flags.DEFINE_string('out', 'pretrained', 'Where the model and '
                           'models.json go.')
_STEPS = flags.DEFINE_integer('steps', 500, 'Gradient steps.')
_BATCH = flags.DEFINE_integer('batch', 1024, 'States per task per step.')
_ROLLOUT = flags.DEFINE_integer('rollout_steps', 500, 'Control steps per env '
                                'of each source\'s rollouts (5 episodes).')
_ENVS = flags.DEFINE_integer('envs', 10, 'Envs per source.')
_SEED = flags.DEFINE_integer('seed', 0, 'Weights, minibatches and rollouts.')
_EVAL = flags.DEFINE_integer('eval_episodes', 100, 'Deterministic episodes '
                             'per trained-on task (0: none).')


def _task_info(task_id):
  domain, goal = task_id.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, [0], 1)
  return agents.TaskInfo(task_id, venv.state_spec.names,
                         venv.action_spec.names)


def run_ppo(architecture, task_ids, out, name, rounds, seed, eval_episodes,
            command):
  """Route (b): PPO on the tasks, round-robin; writes the model and its
  index entry (`trained_on` holds the tasks, no source models)."""
  start = time.time()
  config = agents.PPOConfig(architecture=architecture)
  state, log_std, history = pretrain.multi_morphology_ppo(
      architecture, task_ids, rounds, config, seed,
      log_every=max(rounds // 10, 1))
  infos = [_task_info(t) for t in task_ids]
  budget = {'rounds': rounds, 'updates_per_task': rounds,
            'env_steps_per_task': rounds * config.num_envs
            * config.rollout_length, 'seed': seed,
            'success_last_tenth': np.nanmean(
                history[-max(rounds // 10, 1):], 0).round(4).tolist(),
            'seconds': None}
  trained_on = [{'task': t, 'source_sha256': None} for t in task_ids]
  return _write(architecture, 'ppo', infos, state, log_std, config, out,
                f'{name}_{architecture}_ppo.pt', trained_on, budget, start,
                eval_episodes, command)


def run(architecture, source_ids, sources_dir, out, name, steps, batch,
        rollout_steps, envs, seed, eval_episodes, command):
  """Distils, writes the model and its index entry; returns the entry."""
  sources_dir = sources_dir or baselines.default_sources_dir('paper')
  infos, data, trained_on, log_stds = [], [], [], []
  start = time.time()
  for k, task_id in enumerate(source_ids):
    path = baselines.source_path(task_id, sources_dir)
    info = _task_info(task_id)
    source = SourceModel(task_id, path, info.state_names, info.action_names)
    obs, mean, value = pretrain.source_rollouts(source, task_id,
                                                rollout_steps, seed + k, envs)
    infos.append(info)
    data.append((info, obs, mean, value))
    trained_on.append({'task': task_id, 'source_sha256': file_sha256(path)})
    log_stds.append(float(source.log_std.mean()))
  collected = time.time() - start
  print(f'{len(source_ids)} sources x {rollout_steps * envs} states '
        f'collected in {collected:.0f} s', flush=True)
  config = agents.PPOConfig(architecture=architecture)
  state, history = pretrain.distill(architecture, data, config, steps=steps,
                                    batch=batch, seed=seed,
                                    log_every=max(steps // 10, 1))
  budget = {'steps': steps, 'batch_per_task': batch,
            'states_per_source': rollout_steps * envs,
            'learning_rate': 1e-3, 'seed': seed,
            'loss_first': history[:10].mean(0).tolist(),
            'loss_last': history[-10:].mean(0).tolist()}
  return _write(architecture, 'distill', infos, state,
                float(np.mean(log_stds)), config, out,
                f'{name}_{architecture}.pt', trained_on, budget, start,
                eval_episodes, command)


def _write(architecture, route, infos, state, log_std, config, out, filename,
           trained_on, budget, start, eval_episodes, command):
  """Writes the model, measures it on its tasks, and records it in
  models.json; returns (path, entry)."""
  os.makedirs(out, exist_ok=True)
  path = os.path.join(out, filename)
  budget = dict(budget, seconds=round(time.time() - start, 1))
  feature_names = links.LinkLayout(infos[0]).feature_names
  pretrain.save_model(path, state, log_std, config, feature_names,
                      trained_on, budget)
  quality = {}
  for info in infos if eval_episodes else ():
    agent = agents.ModularZeroShot(info, [0], config, (),
                                   {'pretrained': path}, architecture)
    success, _ = evaluate(agent, info.task_id, episodes=eval_episodes)
    quality[info.task_id] = round(float(success[0]), 4)
    print(f'{info.task_id}: deterministic success {quality[info.task_id]:.2f}',
          flush=True)
  pretrain.save_model(path, state, log_std, config, feature_names,
                      trained_on, budget, quality)
  entry = {'architecture': architecture, 'route': route,
           'sha256': file_sha256(path), 'trained_on': trained_on,
           'success': quality, 'budget': budget, 'command': command,
           'commit': jobs.code_version(), 'machine': machine_lib.info()}
  index = pretrain.read_index(out)
  index[filename] = entry
  with atomic.atomic_open(os.path.join(out, pretrain.INDEX), 'w') as f:
    json.dump(index, f, indent=1, sort_keys=True)
    f.write('\n')
  return path, entry


def main(argv):
  if len(argv) > 1:
    raise SystemExit(f'error: unexpected arguments {argv[1:]}.')
  command = ' '.join(['python', '-m', 'launch.pretrain'] + sys.argv[1:])
  try:
    if _TIER.value not in TIERS and not _SOURCES.value:
      raise ValueError(f'--tier must be one of {", ".join(TIERS)}, got '
                       f'{_TIER.value!r}.')
    for flag in (_STEPS, _BATCH, _ROLLOUT, _ENVS, _ROUNDS):
      if flag.value < 1:
        raise ValueError(f'--{flag.name} must be >= 1, got {flag.value}.')
    sources = _SOURCES.value or TIERS[_TIER.value].split(',')
    # A tier's own name, or one that names the sources (a second custom set
    # does not overwrite the first).
    name = next((t for t, s in TIERS.items() if s.split(',') == sources),
                None) or 'custom-' + hashlib.sha256(
                    ','.join(sorted(sources)).encode()).hexdigest()[:8]
    sources_dir = (shipped.inputs([_SOURCES_DIR.value], 'source set')[0]
                   if _SOURCES_DIR.value else '')
    if _ROUTE.value == 'ppo':  # The sources' tasks, not their models.
      path, entry = run_ppo(_ARCH.value, sources, _OUT.value, name,
                            _ROUNDS.value, _SEED.value, _EVAL.value, command)
      print(f'wrote {path} (sha256 {entry["sha256"][:12]}...) and '
            f'{os.path.join(_OUT.value, pretrain.INDEX)}')
      return
    for task_id in sources:  # Every model exists before minutes of work.
      path = baselines.source_path(task_id, sources_dir or None, 'paper')
      if not os.path.exists(path):
        raise ValueError(f'no source model {path} for {task_id}.')
    path, entry = run(_ARCH.value, sources, sources_dir, _OUT.value, name,
                      _STEPS.value, _BATCH.value, _ROLLOUT.value, _ENVS.value,
                      _SEED.value, _EVAL.value, command)
  except (ValueError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  except KeyboardInterrupt:
    raise SystemExit(f'interrupted; {pretrain.INDEX} is unchanged') from None
  print(f'wrote {path} (sha256 {entry["sha256"][:12]}...) and '
        f'{os.path.join(_OUT.value, pretrain.INDEX)}')


if __name__ == '__main__':
  app.run(main)

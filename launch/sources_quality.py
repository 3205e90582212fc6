"""How good is each source model, on its own task and for its targets?

    python -m launch.sources_quality [SET_DIR ...] \
        [--target_workdirs=DIR,...] [--episodes=32] [--target_episodes=24]

For every source of every set (a directory with `sources.json` and its
`<domain>_<task>.pt` files; default: both shipped sets, `baselines/sources/`
(GAE protocol) and `baselines/sources/paper/` (paper protocol)):

1. `own`: deterministic success and mean return on fresh episodes
   (`agents.evaluate`, as the export measured them), and the critic's RMSE
   and explained variance 1 - Var(G - V) / Var(G) against G, the discounted
   return-to-go (the source's gamma) of its own stochastic policy, over the
   states of every ended episode. A termination ends G with 0; a truncation
   bootstraps it with the critic's own V(final observation), the target the
   critic was trained on (eqs. 7, 15; PPO's `bootstrap_truncation`).
2. `targets`: on each target of a given PPO workdir of the source's own
   protocol that serves it (its `config.json` `sources`), Spearman's rank
   correlation between V_S (`agents.sources.SourceModel`, under each rule
   of `CONSTANT_INPUTS`) and the target PPO's critic V_T at the end of its
   training, on states its stochastic policy visits: per run, and the mean,
   min and max over every run of every such workdir.

The results go into each source's entry of its set's `sources.json` as
`quality` (the other keys are kept), written atomically; the .pt files are
only read. The shipped sets' numbers are in docs/agents.md.
"""

import glob
import json
import os
import re
import sys

from absl import app
from absl import flags

os.environ.setdefault('MUJOCO_GL', 'egl')

# pylint: disable=wrong-import-position
import numpy as np  # noqa: E402

import baselines  # noqa: E402
import hetero_suite  # noqa: E402
from agents.evaluate import evaluate  # noqa: E402
from agents.evaluate import load_policy  # noqa: E402
from agents.sources import CONSTANT_INPUTS  # noqa: E402
from agents.sources import SourceModel  # noqa: E402
from configs import protocols  # noqa: E402
from configs import base  # noqa: E402
from hetero_suite import atomic  # noqa: E402
from launch.scoring import shipped  # noqa: E402
from launch.scoring import critic_fit  # noqa: E402
# pylint: enable=wrong-import-position

_TARGET_WORKDIRS = flags.DEFINE_list(
    'target_workdirs', [], 'PPO workdirs of the targets; none: no targets.')
_EPISODES = flags.DEFINE_integer(
    'episodes', 32, 'Ended episodes of each source\'s stochastic policy.')
_ENVS = flags.DEFINE_integer('envs', 16, 'Envs of those rollouts.')
_TARGET_EPISODES = flags.DEFINE_integer(
    'target_episodes', 24, 'Ended episodes per target PPO run.')
_EVAL_EPISODES = flags.DEFINE_integer(
    'eval_episodes', 100, 'Deterministic evaluation episodes per source.')
_SEED = flags.DEFINE_integer('seed', 20_000, 'Offset of the rollouts\' env '
                             'seeds (apart from training and evaluation).')
TARGET_ENVS = 8  # Envs per target run, as PPO trains (Table II).


def protocol_of(ppo_config):
  """The protocol whose values a PPO config holds ('custom' if none)."""
  for name, values in protocols.PROTOCOLS.items():
    if values and all(ppo_config.get(key.split('.', 1)[1]) == value
                      for key, value in values.items()):
      return name
  return 'custom'


# -- rollouts ------------------------------------------------------------------

def rollout(agent, task_id, envs, episodes, time_limit, seed):
  """Every run's stochastic policy until each run has `episodes` ended.

  Acts with `agent.policy` and noise of its own, so the agent's normaliser
  is left as trained (`act` would fold these states into it).

  Returns:
    {'obs': [T, R, B, D], 'values', 'rewards', 'final_values' (V of the
    final observation where truncated): [T, R, B], 'terminated',
    'truncated': bool [T, R, B]}.
  """
  domain, task = task_id.split('/')
  runs = agent.num_seeds
  venv = hetero_suite.VectorEnv.for_seeds(
      domain, task, [seed + s for s in agent.seeds], envs,
      task_kwargs={'time_limit': time_limit})
  rng = np.random.default_rng(seed)
  shape, steps = (runs, envs), []
  obs = venv.reset().reshape(runs, envs, -1)
  ended = np.zeros(runs, dtype=np.int64)
  while (ended < episodes).any():
    mean, log_std = agent.policy(obs)
    mean = mean.double().numpy()
    actions = mean + np.exp(log_std.double().numpy()) * rng.standard_normal(
        mean.shape)
    next_obs, reward, terminated, truncated, info = venv.step(
        np.clip(actions, -1.0, 1.0).reshape(venv.num_envs, -1))
    terminated, truncated = terminated.reshape(shape), truncated.reshape(shape)
    final_values = np.zeros(shape)
    if truncated.any():
      final = np.nan_to_num(info['final_observation']).reshape(runs, envs, -1)
      final_values = np.where(truncated, agent.value(final), 0.0)
    steps.append((obs, agent.value(obs), reward.reshape(shape), final_values,
                  terminated, truncated))
    ended += (terminated | truncated).sum(1)
    obs = next_obs.reshape(runs, envs, -1)
  keys = ('obs', 'values', 'rewards', 'final_values', 'terminated',
          'truncated')
  columns = zip(*steps, strict=True)
  return {k: np.stack(v) for k, v in zip(keys, columns, strict=True)}


def own_quality(agent, task_id, time_limit, episodes, envs, eval_episodes,
                seed):
  """The `own` record of a one-run PPO agent (see the module docstring)."""
  cfg = agent.config
  envs_per_seed = min(10, eval_episodes)
  eval_episodes = -(-eval_episodes // envs_per_seed) * envs_per_seed  # Run.
  success, mean_return = evaluate(agent, task_id, episodes=eval_episodes,
                                  envs_per_seed=envs_per_seed,
                                  time_limit=time_limit)
  roll = rollout(agent, task_id, envs, episodes, time_limit, seed)
  truncated = roll['truncated']
  if not cfg.bootstrap_truncation:  # Then its critic saw the limit as final.
    roll['terminated'] |= truncated
    truncated = np.zeros_like(truncated)
  returns = critic_fit.returns_to_go(roll['rewards'], roll['terminated'], truncated,
                          roll['final_values'], cfg.gamma)
  keep = np.isfinite(returns)
  ends = roll['terminated'] | truncated
  ev = critic_fit.explained_variance(returns[keep], roll['values'][keep])
  return {'deterministic_success': float(success[0]),
          'deterministic_return': float(mean_return[0]),
          'eval_episodes': eval_episodes,
          'critic_rmse': critic_fit.rmse(returns[keep], roll['values'][keep]),
          'critic_explained_variance': ev if np.isfinite(ev) else None,
          'episodes': int(ends.sum()), 'states': int(keep.sum()),
          'gamma': cfg.gamma, 'time_limit': time_limit,
          'bootstrap_truncation': cfg.bootstrap_truncation}


def target_runs(paths, target, time_limit, episodes, seed):
  """(state names, action names, [(states [N, D], V_T [N])] per PPO run of
  the checkpoints `paths`), on states their stochastic policies visit."""
  runs = []
  for path in paths:
    agent, payload = load_policy(path)
    roll = rollout(agent, target, TARGET_ENVS, episodes, time_limit, seed)
    runs += [(roll['obs'][:, k].reshape(-1, roll['obs'].shape[-1]),
              roll['values'][:, k].reshape(-1))
             for k in range(agent.num_seeds)]
  return payload['state_names'], payload['action_names'], runs


# -- the sets ------------------------------------------------------------------

def source_time_limit(index, entry):
  """The episode length a source trained with: its entry's `time_limit`
  (the export records it), a `--config.time_limit=` in its set's command,
  else the base config's."""
  if 'time_limit' in entry:
    return float(entry['time_limit'])
  match = re.search(r'--config\.time_limit=(\S+)', index.get('command', ''))
  if match:
    return float(match.group(1))
  return float(base.get_config().time_limit)


def _read_json(path, what, keys):
  """The JSON object at `path`, which must hold `keys`.

  Raises:
    ValueError: naming the path and what it should be.
  """
  try:
    with open(path) as f:
      data = json.load(f)
  except (OSError, ValueError) as err:
    raise ValueError(f'{os.path.dirname(path) or "."} is not {what}: '
                     f'{err}') from None
  missing = [k for k in keys if not isinstance(data, dict) or k not in data]
  if missing:
    raise ValueError(f'{path} is not {what}: it lacks {", ".join(missing)}.')
  return data


def read_set(set_dir):
  """A source set's `sources.json`, after checking that its models exist."""
  index = _read_json(os.path.join(set_dir, 'sources.json'),
                     'a source set (sources.json and its models)',
                     ('sources',))
  for entry in index['sources']:
    if not os.path.isfile(os.path.join(set_dir, entry.get('file', ''))):
      raise ValueError(f'{set_dir}/sources.json names a model that is not '
                       f'there: {entry}.')
  return index


def read_workdir(workdir):
  """A target PPO workdir's config.json, after checking its checkpoints."""
  config = _read_json(os.path.join(workdir, 'config.json'),
                      'a workdir of launch.run',
                      ('targets', 'sources', 'ppo', 'episodes', 'num_seeds',
                       'time_limit', 'command'))
  for target in config['targets'].split(','):
    if not _checkpoints(workdir, target):
      raise ValueError(f'{workdir} has no PPO checkpoint of {target} '
                       '(checkpoints/<target>__ppo__s*.pt); train one with '
                       '--config.methods=ppo.')
  return config


def _checkpoints(workdir, target):
  return sorted(glob.glob(os.path.join(
      workdir, 'checkpoints', target.replace('/', '_') + '__ppo__s*.pt')))


def target_quality(source_id, path, protocol, workdirs, cache):
  """The `targets` and `target_workdirs` of one source (module docstring)."""
  rhos, used = {}, []
  for workdir, config in workdirs.items():
    if (protocol_of(config['ppo']) != protocol
        or source_id not in config['sources'].split(',')):
      continue  # Like for like only: the workdir's protocol and sources.
    used.append({'workdir': workdir, 'protocol': protocol,
                 **{k: config[k] for k in ('episodes', 'num_seeds',
                                           'time_limit', 'command')}})
    for target in config['targets'].split(','):
      if (workdir, target) not in cache:
        cache[workdir, target] = target_runs(
            _checkpoints(workdir, target), target, config['time_limit'],
            _TARGET_EPISODES.value, _SEED.value)
      names, actions, runs = cache[workdir, target]
      model = SourceModel(source_id, path, names, actions)
      for rule in CONSTANT_INPUTS:
        sees = model.with_constant_inputs(rule)
        rhos.setdefault(target, {r: [] for r in CONSTANT_INPUTS})[rule] += [
            critic_fit.spearman(sees.value(states), v_t) for states, v_t in runs]
  return {t: {r: critic_fit.summarise(c) for r, c in per_rule.items()}
          for t, per_rule in rhos.items()}, used


def measure_set(set_dir, index, workdirs, command):
  """Measures every source of `set_dir` (`index`: its sources.json) and
  writes `quality` into its `sources.json` (`workdirs`: {target PPO
  workdir: its config}); prints a markdown row per source and target."""
  cache = {}
  for entry in index['sources']:
    path = os.path.join(set_dir, entry['file'])
    agent, payload = load_policy(path)
    own = own_quality(agent, entry['task'], source_time_limit(index, entry),
                      _EPISODES.value, _ENVS.value, _EVAL_EPISODES.value,
                      _SEED.value)
    protocol = protocol_of(payload['config'])
    targets, used = target_quality(entry['task'], path, protocol, workdirs,
                                   cache)
    entry['quality'] = {'own': own, 'protocol': protocol, 'targets': targets,
                        'target_episodes': _TARGET_EPISODES.value,
                        'target_workdirs': used, 'command': command}
    head = (f'| {os.path.relpath(set_dir)} | {entry["task"]} | '
            f'{own["deterministic_success"]:.2f} | {own["critic_rmse"]:.2f} | '
            f'{_fmt(own["critic_explained_variance"], 3)} |')
    for target, rules in sorted(targets.items()) or [('-', None)]:
      cells = [f'{_fmt(s["spearman_mean"])} [{_fmt(s["spearman_min"])}, '
               f'{_fmt(s["spearman_max"])}]' for s in (rules or {}).values()]
      cells = cells or ['-'] * len(CONSTANT_INPUTS)
      print(head, target, '|', ' | '.join(cells), '|', flush=True)
  with atomic.atomic_open(os.path.join(set_dir, 'sources.json'), 'w') as f:
    json.dump(index, f, indent=1)


def _fmt(x, digits=2):
  return '-' if x is None or not np.isfinite(x) else f'{x:.{digits}f}'


def main(argv):
  command = ' '.join(['python', '-m', 'launch.sources_quality']
                     + sys.argv[1:])
  try:
    # `baselines/sources/paper`, as the docs write it, from any folder.
    set_dirs = shipped.inputs(argv[1:], 'source set') or [
        baselines.SOURCES_DIR, baselines.shipped_sources_dir('paper')]
    for name in ('episodes', 'envs', 'target_episodes', 'eval_episodes'):
      if getattr(flags.FLAGS, name) < 1:
        raise ValueError(f'--{name} must be >= 1, got '
                         f'{getattr(flags.FLAGS, name)}.')
    # Every input is checked before the first (minutes-long) measurement.
    indexes = {d: read_set(d) for d in set_dirs}
    workdirs = {w: read_workdir(w) for w in _TARGET_WORKDIRS.value}
    print('| set | source | success | critic RMSE | EV | target | '
          + ' | '.join(f'rho {r}' for r in CONSTANT_INPUTS) + ' |\n'
          + '|---|---|---:|---:|---:|---|' + '---:|' * len(CONSTANT_INPUTS))
    for set_dir, index in indexes.items():
      measure_set(set_dir, index, workdirs, command)
  except (ValueError, OSError) as err:
    raise SystemExit(f'error: {err}') from None


if __name__ == '__main__':
  app.run(main)

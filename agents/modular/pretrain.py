"""Pretraining a modular policy by distillation of the source models
(MxT-Bench, Furuta et al. ICLR 2023): route (a) of the modular family.

Each source model acts on its own task (its policy's samples, so the data
cover its states and their neighbourhood), and one modular network (one
run) learns on all of them at once: the actor by behaviour cloning of the
source's executed mean (clipped to [-1, 1], as kickstarting's target), the
critic by regression on the source critic's V_S on the same states
(`distillation_loss`). Every task is in every step's loss, a minibatch of
each. The normaliser's statistics are per feature (`links`), pooled over
all the tasks' data and then fixed; the shared log std is the mean of the
sources' log stds.

A pretrained model is one file (`save_model`, read by `load_model` with
`torch.load(weights_only=True)`): the networks, the normaliser, the log
std, the PPO config they were built under, and what they were trained on
(each source's task and the SHA-256 of its model file), so that an agent
can check it was pretrained on the experiment's own sources
(`find_pretrained`).
"""

import json
import os
from typing import Dict, Sequence

import numpy as np
import torch

import hetero_suite
from agents import architectures
from agents import checkpoint
from agents import core
from agents.modular import links
from agents.normalizer import FeatureNormalizer
from agents.sources import file_sha256
from agents.ppo.config import PPOConfig
from hetero_suite import atomic

FORMAT = 'hetero-suite-modular/1'
INDEX = 'models.json'


def distillation_loss(mean, value, target_mean, target_value):
  """Behaviour cloning plus value regression, per task batch.

  Args:
    mean: the network's action mean [B, A]; target_mean: the source's
      (clipped) [B, A].
    value: the network's V [B]; target_value: the source critic's [B].

  Returns:
    (actor loss, critic loss): the mean over the batch of the squared
    error summed over action dims, and half the mean squared error of V.
  """
  actor = (mean - target_mean).pow(2).sum(-1).mean()
  critic = 0.5 * (value - target_value).pow(2).mean()
  return actor, critic


def source_rollouts(source, task_id, steps, seed, envs=10):
  """The source policy's samples on its own task, with its targets.

  Args:
    source: an `agents.sources.SourceModel` built for `task_id`.
    task_id: its own task, e.g. 'reacher2/G1'.
    steps: control steps per env.
    seed: the envs' and the action noise's seed.
    envs: parallel envs.

  Returns:
    (obs [K, D], target_mean [K, A], target_value [K]) for K = envs *
    steps states.
  """
  domain, goal = task_id.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, [seed], envs)
  rng = np.random.default_rng(seed)
  obs, out = venv.reset(), []
  for _ in range(steps):
    mean, std = source.policy(obs)
    executed = np.clip(mean, -1.0, 1.0)
    out.append((obs.copy(), executed, source.value(obs)))
    action = np.clip(mean + std * rng.normal(size=mean.shape), -1.0, 1.0)
    obs, *_ = venv.step(action)
  obs, target_mean, target_value = (np.concatenate(x) for x in zip(*out, strict=True))
  return obs, target_mean, target_value


def pooled_normalizer(tasks: Sequence[core.TaskInfo], observations):
  """One per-feature normaliser over every task's observations (exact
  pooling: Chan et al.'s merge, task after task)."""
  layouts = [links.LinkLayout(t) for t in tasks]
  for layout in layouts[1:]:
    links.check_same_features(layouts[0], layout)
  shared = FeatureNormalizer(1, layouts[0].dim_feature,
                             len(layouts[0].feature_names))
  for layout, obs in zip(layouts, observations, strict=True):
    view = view_for(shared, layout)
    view.update(np.asarray(obs)[None])
    shared.load_state_dict(view.state_dict())
  return shared


def view_for(norm, layout):
  """A copy of the per-feature normaliser `norm` that reads `layout`'s
  dims (the statistics are per feature: the same for any link count)."""
  view = FeatureNormalizer(norm.mean.shape[0], layout.dim_feature,
                           len(layout.feature_names))
  view.load_state_dict(norm.state_dict())
  return view


def distill(architecture, data, config=None, steps=2000, batch=256,
            learning_rate=1e-3, seed=0, log_every=0):
  """Distils the sources' data into one modular network.

  Args:
    architecture: 'smp' or 'transformer' (or a modular import path).
    data: [(TaskInfo, obs [K, D], target_mean [K, A], target_value [K])],
      one per source task.
    config: the PPO config the networks are built under (hidden,
      num_layers); `architecture` is set in it.
    steps: gradient steps, each on a minibatch of every task.
    batch: states per task per step.
    learning_rate: Adam's.
    seed: the weights' and the minibatches' seed.
    log_every: print the losses every this many steps (0: never).

  Returns:
    (state, history): the model's state (`save_model`'s `state`) and the
    per-step summed losses [steps, 2] (actor, critic).
  """
  cfg = PPOConfig.from_any(config, architecture=architecture)
  arch = architectures.resolve(cfg.architecture)
  if not arch.shared_log_std:
    raise ValueError(f'distillation builds a modular network; '
                     f'{architecture!r} is not one (smp, transformer).')
  tasks = [d[0] for d in data]
  layouts = [links.LinkLayout(t) for t in tasks]
  generators = [torch.Generator().manual_seed(seed)]
  first = tasks[0]
  actor = arch.network(generators, first, 'actor', first.act_dim, 0.01, cfg)
  critic = arch.network(generators, first, 'critic', 1, 1.0, cfg)
  norm = pooled_normalizer(tasks, [d[1] for d in data])
  inputs = []
  for layout, (_, obs, mean, value) in zip(layouts, data, strict=True):
    z = view_for(norm, layout).normalize(np.asarray(obs)[None])[0]
    inputs.append(tuple(torch.as_tensor(x, dtype=torch.float32)
                        for x in (z, mean, value)))
  params = list(actor.parameters()) + list(critic.parameters())
  optimizer = torch.optim.Adam(params, lr=learning_rate)
  history = np.zeros((steps, 2))
  for step in range(steps):
    total_actor = total_critic = 0.0
    for layout, (z, mean, value) in zip(layouts, inputs, strict=True):
      idx = torch.randint(len(z), (batch,), generator=generators[0])
      zb = z[idx][None]
      a_loss, c_loss = distillation_loss(
          actor(zb, layout=layout)[0], critic(zb, layout=layout)[0, :, 0],
          mean[idx], value[idx])
      total_actor = total_actor + a_loss
      total_critic = total_critic + c_loss
    optimizer.zero_grad()
    (total_actor + total_critic).backward()
    optimizer.step()
    history[step] = (float(total_actor.detach()), float(total_critic.detach()))
    if log_every and (step + 1) % log_every == 0:
      print(f'step {step + 1}/{steps}: actor {history[step, 0]:.4f}, '
            f'critic {history[step, 1]:.3f}', flush=True)
  state = {'actor': actor.state_dict(), 'critic': critic.state_dict(),
           'obs_norm': {k: torch.as_tensor(v)
                        for k, v in norm.state_dict().items()}}
  return state, history


def save_model(path, state, log_std, config, feature_names, trained_on,
               budget, quality=None):
  """Writes a pretrained modular model atomically.

  Args:
    state: {'actor', 'critic', 'obs_norm'} of one run.
    log_std: the shared log std (a float).
    config: the PPOConfig (or its dict) the networks were built under.
    feature_names: the normaliser's features (`LinkLayout.feature_names`).
    trained_on: [{'task': id, 'source_sha256': hex}], one per source.
    budget: how it was trained (steps, batch, data sizes, ...).
    quality: {task: deterministic success} on the tasks trained on.
  """
  payload = {'format': FORMAT, 'config': dict(PPOConfig.from_any(
      config).to_dict()), 'feature_names': list(feature_names),
             'trained_on': list(trained_on), 'budget': dict(budget),
             'quality': dict(quality or {}), 'state': state,
             'log_std': torch.tensor(float(log_std))}
  with atomic.atomic_open(path, 'wb') as f:
    torch.save(payload, f)


def load_model(path) -> Dict:
  """A pretrained model's payload.

  Raises:
    ValueError: naming the file if it is missing, corrupt, or not a
      pretrained modular model.
  """
  return checkpoint.load(path, FORMAT, 'Pretrained model',
                         'a pretrained modular model')


PARTS = ('actor', 'log_std', 'critic', 'obs_norm')


def load_into(agent, payload, path='the pretrained model', parts=PARTS):
  """Every run of a PPO `agent` with a modular architecture starts from the
  pretrained model: networks, shared log std and normaliser statistics
  (those of `parts`; the others keep the agent's own initialisation).

  Raises:
    ValueError: one line, if the model's architecture, network sizes or
      features differ from the agent's.
  """
  cfg = payload['config']
  mine = agent.config
  if cfg['architecture'] != mine.architecture:
    raise ValueError(f'{path} has architecture {cfg["architecture"]!r}; the '
                     f'agent has {mine.architecture!r}.')
  if bool(cfg.get('norm_obs', True)) != bool(mine.norm_obs):
    raise ValueError(f'{path} was trained on normalised observations '
                     f'(norm_obs {cfg.get("norm_obs", True)}); the agent has '
                     f'ppo.norm_obs={mine.norm_obs} (valid: '
                     f'{cfg.get("norm_obs", True)}).')
  layout = links.LinkLayout(agent.task)
  if tuple(payload['feature_names']) != layout.feature_names:
    raise ValueError(f'{path} was trained on features '
                     f'{payload["feature_names"]}; {agent.task.task_id} has '
                     f'{list(layout.feature_names)}.')
  runs = agent.num_seeds

  def tiled(state):
    return {k: v.expand(runs, *v.shape[1:]).clone() for k, v in state.items()}

  unknown = [p for p in parts if p not in PARTS]
  if unknown:
    raise ValueError(f'Unknown parts {unknown} of a pretrained model; valid: '
                     f'{", ".join(PARTS)}.')
  state = payload['state']
  try:
    for part in ('actor', 'critic'):
      if part in parts:
        getattr(agent, part).load_state_dict(tiled(state[part]))
  except RuntimeError as err:  # Another size of network.
    first = str(err).strip().splitlines()[-1].strip()
    raise ValueError(f'{path} does not fit the agent\'s networks: '
                     f'{first}') from None
  if 'log_std' in parts:
    with torch.no_grad():
      agent.log_std.fill_(float(payload['log_std']))
  if 'obs_norm' in parts:
    agent.obs_norm.load_state_dict(
        {k: np.repeat(v.numpy(), runs, 0)
         for k, v in state['obs_norm'].items()})


def read_index(directory):
  """`models.json` of a directory of pretrained models ({} if none)."""
  path = os.path.join(directory, INDEX)
  if not os.path.exists(path):
    return {}
  with open(path) as f:
    return json.load(f)


def find_pretrained(architecture, sources, directory):
  """The pretrained model of `architecture` whose training sources are
  exactly `sources` (the same tasks, the same model files by SHA-256), by
  distillation (route (a); a route (b) model is named by
  `modular.pretrained`).

  Args:
    architecture: 'smp' or 'transformer'.
    sources: the experiment's `agents.sources.SourceModel`s.
    directory: where to look: the caller's (the launcher passes the shipped
      `baselines/modular/`, `launch.sweep.jobs.make_agent`).

  Raises:
    ValueError: one line naming the sources and the command that
      pretrains such a model, where none is found.
  """
  if not directory:
    raise ValueError(f'No directory of pretrained {architecture} models was '
                     'given: pass pretrained_dir (the launcher passes the '
                     'shipped baselines/modular), or name a model file in '
                     'modular.pretrained.')
  wanted = sorted((s.source_id, s.sha256) for s in sources)
  for name, entry in sorted(read_index(directory).items()):
    got = sorted((t['task'], t['source_sha256'])
                 for t in entry['trained_on'])
    if (entry['architecture'] == architecture and got == wanted
        and entry.get('route', 'distill') == 'distill'):
      path = os.path.join(directory, name)
      if file_sha256(path) != entry['sha256']:
        raise ValueError(f'{path} is not the model {INDEX} describes (its '
                         'SHA-256 differs); pretrain it again.')
      return path
  ids = ','.join(s.source_id for s in sources)
  raise ValueError(
      f'No pretrained {architecture} model in {directory} was trained on '
      f'these sources ({ids}, these model files); pretrain one with '
      f'python -m launch.pretrain --architecture={architecture} '
      f'--sources={ids} --out=DIR, then set modular.pretrained=DIR/FILE.')


class _Bound(torch.nn.Module):
  """A shared modular network seen through one task's layout (PPO calls
  `actor(z)` with no layout)."""

  def __init__(self, net, layout):
    super().__init__()
    self.net, self.layout = net, layout

  def forward(self, z):
    return self.net(z, layout=self.layout)

  def forward_runs(self, z, runs):
    return self.net.forward_runs(z, runs, layout=self.layout)


def multi_morphology_ppo(architecture, task_ids, rounds, config=None, seed=0,
                         log_every=0):
  """Route (b), SMP's own: one modular network trained by PPO on the source
  tasks themselves, round-robin, goal-conditioned through the goal dims.

  One PPO per task (one run each, `config`'s rollout) shares the actor, the
  critic, the log std and the optimizer; each round gives every task in
  turn one rollout and one update, and the per-feature normaliser's
  statistics pass from task to task, so that they pool every task's
  observations exactly.

  Args:
    architecture: 'smp' or 'transformer'.
    task_ids: the source tasks, e.g. the ladder's eight.
    rounds: rounds of one update per task.
    config: PPO's config (its architecture is replaced).
    seed: the weights', the envs' and the noise's seed.
    log_every: print each task's success every this many rounds (0: never).

  Returns:
    (state, log_std, history): the model's state (`save_model`'s), its
    shared log std, and the success of the episodes each task ended in each
    round [rounds, tasks] (NaN where none ended).
  """
  from agents import loop  # pylint: disable=import-outside-toplevel
  from agents.ppo.agent import PPO  # pylint: disable=import-outside-toplevel
  cfg = PPOConfig.from_any(config, architecture=architecture)
  infos, venvs = [], []
  for k, task_id in enumerate(task_ids):
    domain, goal = task_id.split('/')
    venvs.append(hetero_suite.VectorEnv.for_seeds(domain, goal, [seed + k],
                                                  cfg.num_envs))
    infos.append(core.TaskInfo(task_id, venvs[-1].state_spec.names,
                               venvs[-1].action_spec.names))
  learners = [PPO(info, [seed + k], cfg) for k, info in enumerate(infos)]
  lead = learners[0]
  actor, critic = lead.actor, lead.critic
  for learner, info in zip(learners, infos, strict=True):
    layout = links.LinkLayout(info)
    links.check_same_features(links.LinkLayout(infos[0]), layout)
    learner.actor, learner.critic = _Bound(actor, layout), _Bound(critic,
                                                                  layout)
    learner.log_std = lead.log_std
    learner.optimizer = lead.optimizer
  stats = lead.obs_norm.state_dict()
  history = np.full((rounds, len(task_ids)), np.nan)
  shape = (1, cfg.num_envs)
  # Each task's envs go on from round to round (an episode spans rounds).
  obs = [venv.reset().reshape(shape + (-1,)) for venv in venvs]
  for n in range(rounds):
    for k, (learner, venv) in enumerate(zip(learners, venvs, strict=True)):
      learner.obs_norm.load_state_dict(stats)
      ended = []
      metrics = None
      while metrics is None:  # One rollout, then its update.
        obs[k], terminated, truncated, info = loop.step(learner, venv,
                                                        obs[k], shape)
        ended += list(info['success'][terminated | truncated])
        metrics = learner.update()
      stats = learner.obs_norm.state_dict()
      if ended:
        history[n, k] = np.mean(ended)
    if log_every and (n + 1) % log_every == 0:
      print(f'round {n + 1}/{rounds}: success '
            + ', '.join(f'{t} {s:.2f}' for t, s in zip(
                task_ids, history[n], strict=True)), flush=True)
  state = {'actor': actor.state_dict(), 'critic': critic.state_dict(),
           'obs_norm': {k: torch.as_tensor(v) for k, v in stats.items()}}
  return state, float(lead.log_std.detach().mean()), history

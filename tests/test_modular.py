"""Modular policies: the links read from the state names, one network for
every arm, per-feature normalisation, batching, and the seam's default."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

import agents
import baselines
import hetero_suite
from agents import architectures
from agents import loop
from agents import networks
from agents.modular import links
from agents.modular import pretrain
from agents.normalizer import FeatureNormalizer
from agents.ppo import PPOConfig
from agents.sources import SourceModel
from agents.sources import file_sha256
from tests.test_modular_nets import reference
from launch.scoring import shipped

# One worker under pytest-xdist: the module's fixture is built once.
pytestmark = pytest.mark.xdist_group('modular')

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SMALL = {'num_envs': 2, 'rollout_length': 16, 'update_epochs': 2,
         'num_minibatches': 2}
MODULAR = ('smp', 'transformer')


def _info(task):
  domain, goal = task.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(domain, goal, [0], 1)
  return agents.TaskInfo(task, venv.state_spec.names, venv.action_spec.names)


ARMS = {n: _info(t) for n, t in ((2, 'reacher2/G1'), (3, 'reacher3/g'),
                                 (5, 'insert5/g'), (6, 'insert6/g_prime'))}


def test_links_are_read_from_the_names():
  layout = links.LinkLayout(ARMS[3])
  assert layout.num_links == 3
  assert layout.link_features == ('joint_cos', 'joint_sin')
  names = ARMS[3].state_names
  assert [names[k] for k in layout.link_index[2]] == ['joint_cos/2',
                                                     'joint_sin/2']
  assert layout.global_names == ('goal/x', 'goal/y', 'to_goal/x',
                                 'to_goal/y', 'to_goal/z')
  np.testing.assert_array_equal(layout.action_link, [0, 1, 2])
  # The features are the same for any link count: one normaliser shape.
  assert links.LinkLayout(ARMS[6]).feature_names == layout.feature_names
  z = torch.arange(11, dtype=torch.float32).reshape(1, 1, 11)
  tokens = layout.tokens(z)
  assert tokens.shape == (1, 1, 3, 7)
  # Link 1: joint_cos/1 (dim 1), joint_sin/1 (dim 4), then dims 6-10.
  assert tokens[0, 0, 1].tolist() == [1, 4, 6, 7, 8, 9, 10]


@pytest.mark.parametrize('names,match', [
    (('x/0', 'goal/x'), 'no links'),
    (('joint_cos/0', 'joint_cos/1', 'joint_sin/0', 'goal/x'),
     r"\['joint_sin/1'\] are missing"),
    (('joint_cos/0', 'joint_sin/0', 'wall/x'), 'neither a link'),
])
def test_a_spec_without_links_is_refused_in_one_line(names, match):
  task = agents.TaskInfo('odd/task', names, ('motor/0',))
  for arch in MODULAR:
    with pytest.raises(ValueError, match=match) as err:
      agents.make('ppo', task, [0], dict(SMALL, architecture=arch))
    assert '\n' not in str(err.value)


def test_bad_architecture_names():
  with pytest.raises(ValueError, match='did you mean smp'):
    PPOConfig(architecture='smpp')
  with pytest.raises(ValueError, match="valid: mlp, smp, transformer"):
    PPOConfig(architecture='resnet')
  with pytest.raises(ValueError, match='Cannot import architecture module'):
    agents.make('ppo', ARMS[2], [0], dict(SMALL, architecture='no_such:X'))


@pytest.mark.parametrize('arch', MODULAR)
def test_one_network_acts_on_every_arm(arch):
  cfg = PPOConfig(**SMALL, architecture=arch)
  net = architectures.resolve(arch).network(
      [torch.Generator().manual_seed(s) for s in (0, 1)], ARMS[2], 'actor',
      ARMS[2].act_dim, 0.01, cfg)
  critic = architectures.resolve(arch).network(
      [torch.Generator().manual_seed(s) for s in (0, 1)], ARMS[2], 'critic',
      1, 1.0, cfg)
  rng = np.random.default_rng(0)
  first = None
  for n in (2, 3, 5, 6, 2):
    layout = links.LinkLayout(ARMS[n])
    z = torch.as_tensor(rng.normal(size=(2, 4, ARMS[n].obs_dim)),
                        dtype=torch.float32)
    assert net(z, layout=layout).shape == (2, 4, n)
    assert critic(z, layout=layout).shape == (2, 4, 1)
    # Built for 2 links, on n: the architecture's equations over the n
    # links of this arm's spec (tests/test_modular_nets.py's reference,
    # written link by link), so one set of weights serves every link; a
    # weight per link index, or links read from the wrong dims, would
    # differ.
    with torch.no_grad():
      for network in (net, critic):
        torch.testing.assert_close(network(z, layout=layout),
                                   reference(network, z, layout),
                                   rtol=1e-5, atol=1e-6)
    if n == 2:
      if first is None:
        first = (z, net(z, layout=layout))
      else:  # Serving 3-, 5- and 6-link arms changed nothing for 2 links.
        torch.testing.assert_close(net(first[0], layout=layout), first[1],
                                   rtol=0, atol=0)
  # And the runs' weights differ, each from its own generator.
  assert not torch.allclose(first[1][0], first[1][1])


@pytest.mark.parametrize('arch', MODULAR)
def test_the_links_matter_in_order(arch):
  # Swapping two links' angles changes the actions (the network sees the
  # chain, not a bag of joints).
  cfg = PPOConfig(**SMALL, architecture=arch)
  net = architectures.resolve(arch).network(
      [torch.Generator().manual_seed(3)], ARMS[3], 'actor', 3, 1.0, cfg)
  z = torch.as_tensor(np.random.default_rng(1).normal(size=(1, 1, 11)),
                      dtype=torch.float32)
  swapped = z.clone()
  swapped[..., [0, 3]] = z[..., [1, 4]]
  swapped[..., [1, 4]] = z[..., [0, 3]]
  out, out_swapped = net(z), net(swapped)
  assert not torch.allclose(out[..., [1, 0, 2]], out_swapped, atol=1e-4)


def test_feature_normalizer_by_hand():
  # Dims 0 and 1 are one feature (two links' cos), dim 2 its own.
  norm = FeatureNormalizer(1, [0, 0, 1])
  norm.count[:] = 0.0  # No prior: the batch's own statistics.
  x = np.array([[[1.0, 3.0, 10.0], [5.0, 7.0, 20.0]]])
  norm.update(x)
  # Feature 0's samples 1, 3, 5, 7: mean 4, variance 5; feature 1's 15, 25.
  np.testing.assert_allclose(norm.mean, [[4.0, 15.0]])
  np.testing.assert_allclose(norm.var, [[5.0, 25.0]])
  np.testing.assert_allclose(norm.count, [[4.0, 2.0]])
  np.testing.assert_allclose(
      norm.normalize(np.array([[[4.0, 9.0, 20.0]]])),
      [[[0.0, 5 / np.sqrt(5 + 1e-8), 1.0]]], rtol=1e-7)
  # A second batch folds in as one batch of all four would.
  both = FeatureNormalizer(1, [0, 0, 1])
  both.count[:] = 0.0
  y = np.array([[[2.0, 2.0, 0.0]]])
  both.update(np.concatenate([x, y], 1))
  norm.update(y)
  np.testing.assert_allclose(norm.mean, both.mean)
  np.testing.assert_allclose(norm.var, both.var)
  # A masked run keeps its statistics.
  two = FeatureNormalizer(2, [0, 0, 1])
  two.update(np.ones((2, 3, 3)), mask=np.array([True, False]))
  np.testing.assert_array_equal(two.mean[1], [0.0, 0.0])


@pytest.mark.parametrize('arch', MODULAR)
def test_batched_runs_equal_runs_trained_alone(arch):
  cfg = dict(SMALL, architecture=arch)

  def setup(seeds):
    venv = hetero_suite.VectorEnv.for_seeds('reacher3', 'g', seeds, 2)
    return venv, agents.make('ppo', ARMS[3], seeds, cfg)

  venv, together = setup([0, 5])
  log_together = loop.train(together, venv, 2, episodes=4)
  venv, alone = setup([5])
  log_alone = loop.train(alone, venv, 1, episodes=4)
  assert alone.num_updates[0] >= 2
  np.testing.assert_allclose(log_together.returns[1], log_alone.returns[0],
                             rtol=1e-5)
  for a, b in zip(together.parameters(), alone.parameters(), strict=True):
    torch.testing.assert_close(a[1], b[0], rtol=1e-4, atol=1e-5)
  np.testing.assert_allclose(together.obs_norm.mean[1],
                             alone.obs_norm.mean[0], rtol=1e-5, atol=1e-7)
  assert together.obs_norm.mean.shape == (2, 7)  # Per feature.
  assert together.log_std.shape == (2, 1, 1)  # One std for every link.


def test_mlp_is_todays_ppo():
  # The default builds Table II's MLPs from the run generators in the same
  # order as before the seam (actor, critic): the same initial weights.
  agent = agents.make('ppo', ARMS[3], [4, 7], SMALL)
  assert agent.config.architecture == 'mlp'
  gens = [torch.Generator().manual_seed(s) for s in (4, 7)]
  actor = networks.BatchedMLP(gens, 11, 3, 64, 3, out_gain=0.01)
  critic = networks.BatchedMLP(gens, 11, 1, 64, 3, out_gain=1.0)
  for mine, theirs in ((agent.actor, actor), (agent.critic, critic)):
    for a, b in zip(mine.parameters(), theirs.parameters(), strict=True):
      torch.testing.assert_close(a, b, rtol=0, atol=0)
  assert agent.log_std.shape == (2, 1, 3)
  assert agent.obs_norm.mean.shape == (2, 11)


def test_a_bad_architecture_on_the_command_line_writes_nothing(tmp_path):
  workdir = tmp_path / 'w'
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
       '--config.methods=ppo', '--config.ppo.architecture=smpp',
       f'--workdir={workdir}'], capture_output=True, text=True, cwd=ROOT,
      check=False, env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode != 0
  lines = proc.stderr.strip().splitlines()
  assert len(lines) == 1 and 'did you mean smp' in lines[0], proc.stderr
  assert not workdir.exists()


# -- pretraining by distillation, and the methods that use it ---------------


def _tiny_data(tasks=('reacher2/G1', 'reacher3/g'), k=64, seed=0):
  rng = np.random.default_rng(seed)
  out = []
  for t in tasks:
    info = _info(t)
    obs = rng.normal(size=(k, info.obs_dim))
    out.append((info, obs, np.tanh(obs[:, :info.act_dim]),
                obs[:, -1] * 3.0))
  return out


@pytest.mark.parametrize('arch', MODULAR)
def test_distillation_lowers_its_loss_on_a_fixed_data_set(arch):
  state, history = pretrain.distill(arch, _tiny_data(), dict(SMALL),
                                    steps=60, batch=32, seed=1)
  assert history.shape == (60, 2)
  first, last = history[:5].mean(0), history[-5:].mean(0)
  assert (last < 0.5 * first).all(), (first, last)
  assert state['obs_norm']['mean'].shape == (1, 7)


def test_the_pooled_normaliser_is_per_feature_over_all_tasks():
  data = _tiny_data(k=5)
  norm = pretrain.pooled_normalizer([d[0] for d in data], [d[1] for d in data])
  # joint_cos: reacher2's dims 0-1 and reacher3's 0-2, 5 states each (up
  # to the prior's count of 1e-4).
  samples = np.concatenate([data[0][1][:, :2].ravel(),
                            data[1][1][:, :3].ravel()])
  np.testing.assert_allclose(norm.mean[0, 0], samples.mean(), rtol=1e-4)
  np.testing.assert_allclose(norm.var[0, 0], samples.var(), rtol=1e-3)
  # Its count: every sample of the feature, on top of the prior's 1e-4.
  np.testing.assert_allclose(norm.count[0, 0], samples.size + 1e-4)
  # goal/x: one dim per task.
  goal = np.concatenate([data[0][1][:, 4], data[1][1][:, 6]])
  np.testing.assert_allclose(norm.mean[0, 2], goal.mean(), rtol=1e-4)
  np.testing.assert_allclose(norm.var[0, 2], goal.var(), rtol=1e-3)
  np.testing.assert_allclose(norm.count[0, 2], goal.size + 1e-4)


@pytest.fixture(scope='module')
def tiny_model(tmp_path_factory):
  """A pretrained SMP on two shipped sources' own (short) rollouts."""
  out = tmp_path_factory.mktemp('pretrained')
  ids = ('reacher2/G1', 'reacher2/G2')
  data, trained_on = [], []
  for k, sid in enumerate(ids):
    info = _info(sid)
    path = baselines.source_path(sid)
    source = SourceModel(sid, path, info.state_names, info.action_names)
    obs, mean, value = pretrain.source_rollouts(source, sid, 20, k, envs=2)
    assert obs.shape == (40, 9) and mean.shape == (40, 2)
    assert (np.abs(mean) <= 1).all()
    np.testing.assert_allclose(value, source.value(obs), rtol=1e-5)
    data.append((info, obs, mean, value))
    trained_on.append({'task': sid, 'source_sha256': file_sha256(path)})
  config = PPOConfig(**SMALL, architecture='smp')
  state, _ = pretrain.distill('smp', data, config, steps=20, batch=16)
  path = str(out / 'two_smp.pt')
  pretrain.save_model(path, state, -0.7, config,
                      links.LinkLayout(data[0][0]).feature_names, trained_on,
                      {'steps': 20})
  with open(out / pretrain.INDEX, 'w') as f:
    json.dump({'two_smp.pt': {'architecture': 'smp', 'sha256':
                              file_sha256(path), 'trained_on': trained_on}},
              f)
  return str(out), path, ids


def _sources_for(task, ids):
  info = _info(task)
  return [SourceModel(s, baselines.source_path(s), info.state_names,
                      info.action_names) for s in ids]


def test_modular_critic_takes_the_critic_and_normaliser_alone(tiny_model):
  # modular_critic: the pretrained critic and normaliser, bit for bit, under
  # the actor and log std that PPO on smp starts with for the same seeds.
  _, path, _ = tiny_model
  options = {'pretrained': path}
  finetune = agents.make('modular_finetune', ARMS[5], [0, 1], SMALL,
                         options=options, architecture='smp')
  critic = agents.make('modular_critic', ARMS[5], [0, 1], SMALL,
                       options=options, architecture='smp')
  fresh = agents.make('ppo', ARMS[5], [0, 1], dict(SMALL, architecture='smp'))
  for a, b in zip(critic.critic.parameters(), finetune.critic.parameters(),
                  strict=True):
    assert torch.equal(a, b)
  for a, b, c in zip(critic.actor.parameters(), fresh.actor.parameters(),
                     finetune.actor.parameters(), strict=True):
    assert torch.equal(a, b) and not torch.equal(a, c)
  assert torch.equal(critic.log_std, fresh.log_std)
  np.testing.assert_allclose(finetune.log_std.detach().numpy(), -0.7)
  # The whole normaliser: its mean, variance and count.
  for stat in ('mean', 'var', 'count'):
    np.testing.assert_array_equal(getattr(critic.obs_norm, stat),
                                  getattr(finetune.obs_norm, stat))
    assert not np.array_equal(getattr(critic.obs_norm, stat),
                              getattr(fresh.obs_norm, stat)), stat
  with pytest.raises(ValueError, match='Unknown parts'):
    pretrain.load_into(fresh, pretrain.load_model(path), path, ('actr',))


def test_finetune_starts_every_run_from_the_pretrained_network(tiny_model):
  directory, path, ids = tiny_model
  found = pretrain.find_pretrained('smp', _sources_for('insert5/g', ids),
                                   directory)
  assert found == path
  agent = agents.make('modular_finetune', ARMS[5], [0, 1, 2], SMALL,
                      options={'pretrained': path}, architecture='smp')
  payload = pretrain.load_model(path)
  for name, tensor in payload['state']['actor'].items():
    got = agent.actor.state_dict()[name]
    for r in range(3):
      torch.testing.assert_close(got[r], tensor[0], rtol=0, atol=0)
  np.testing.assert_allclose(agent.log_std.detach().numpy(), -0.7)
  for stat in ('mean', 'var', 'count'):
    np.testing.assert_array_equal(getattr(agent.obs_norm, stat)[2],
                                  payload['state']['obs_norm'][stat][0])
  # It learns: PPO's update moves the weights.
  venv = hetero_suite.VectorEnv.for_seeds('insert5', 'g', [0, 1, 2], 2)
  loop.train(agent, venv, 3, episodes=2, max_env_steps=48)
  assert (agent.num_updates >= 1).all()
  assert not torch.equal(agent.actor.state_dict()['down_out.weight'][0],
                         payload['state']['actor']['down_out.weight'][0])


def test_zeroshot_acts_with_the_mean_and_never_learns(tiny_model):
  _, path, _ = tiny_model
  agent = agents.make('modular_zeroshot', ARMS[6], [0, 1], SMALL,
                      options={'pretrained': path}, architecture='smp')
  before = [p.detach().clone() for p in agent.parameters()]
  venv = hetero_suite.VectorEnv.for_seeds('insert6', 'g_prime', [0, 1], 2)
  obs = venv.reset().reshape(2, 2, -1)
  mean, _ = agent.policy(obs)
  np.testing.assert_allclose(agent.act(obs),
                             np.clip(mean.double().numpy(), -1, 1))
  loop.train(agent, venv, 2, episodes=2, max_env_steps=48)
  assert (agent.num_updates >= 1).all()
  for a, b in zip(agent.parameters(), before, strict=True):
    torch.testing.assert_close(a, b, rtol=0, atol=0)


def test_pretrained_models_that_do_not_fit_are_refused_in_one_line(
    tiny_model, tmp_path):
  directory, path, ids = tiny_model
  # Other sources (or other files of them): no such pretrained model.
  with pytest.raises(ValueError, match='pretrain one with') as err:
    pretrain.find_pretrained('smp', _sources_for('insert5/g', ids[:1]),
                             directory)
  assert '\n' not in str(err.value)
  with pytest.raises(ValueError, match='No pretrained transformer'):
    pretrain.find_pretrained('transformer', _sources_for('insert5/g', ids),
                             directory)
  # Another architecture or size than the model's.
  with pytest.raises(ValueError, match='has architecture'):
    agents.make('modular_finetune', ARMS[3], [0], SMALL,
                options={'pretrained': path}, architecture='transformer')
  payload = pretrain.load_model(path)
  payload['state']['actor']['down_out.weight'] = torch.zeros(1, 5, 1)
  other = str(tmp_path / 'other.pt')
  pretrain.save_model(other, payload['state'], -0.7, payload['config'],
                      payload['feature_names'], [], {})
  with pytest.raises(ValueError, match='does not fit the agent') as err:
    agents.make('modular_finetune', ARMS[3], [0], SMALL,
                options={'pretrained': other}, architecture='smp')
  assert '\n' not in str(err.value)
  with pytest.raises(ValueError, match='trained on normalised'):
    agents.make('modular_finetune', ARMS[3], [0],
                dict(SMALL, norm_obs=False), options={'pretrained': path},
                architecture='smp')
  # A file that is not the one models.json describes.
  index = pretrain.read_index(directory)
  index['two_smp.pt']['sha256'] = '0' * 64
  changed = tmp_path / 'changed'
  changed.mkdir()
  (changed / 'two_smp.pt').write_bytes(open(path, 'rb').read())
  (changed / pretrain.INDEX).write_text(json.dumps(index))
  with pytest.raises(ValueError, match='SHA-256 differs'):
    pretrain.find_pretrained('smp', _sources_for('insert5/g', ids),
                             str(changed))
  # Not a pretrained model at all.
  with pytest.raises(ValueError, match='is not a pretrained modular model'):
    pretrain.load_model(baselines.source_path('reacher2/G1'))
  with pytest.raises(ValueError, match='does not exist'):
    pretrain.load_model(str(tmp_path / 'none.pt'))


def test_weight_surgery_refuses_a_modular_network():
  from tests.test_baselines_agents import _sources  # pylint: disable=import-outside-toplevel
  for method in ('finetune', 'source_policy'):
    with pytest.raises(ValueError, match='weight surgery transplants'):
      agents.make(method, ARMS[3], [0], dict(SMALL, architecture='smp'),
                  sources=_sources(), options={'source': 'reacher2/G1'})


@pytest.mark.parametrize('architecture', ['mlp', 'transformer'])
def test_the_ladder_runs_the_new_families_from_the_shipped_model(
    tmp_path, architecture):
  # The command (at a tiny budget), with PPO's architecture at its
  # default and as the transformer: modular_finetune_smp keeps its own, and
  # the others carry the sweep's network in their names.
  workdir = tmp_path / 'w'
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/ladder.py',
       '--config.methods=ppo,modular_finetune_smp,shaping',
       f'--config.ppo.architecture={architecture}',
       '--config.targets=insert6/g', '--config.num_seeds=2',
       '--config.episodes=4', '--config.ppo.rollout_length=16',
       '--config.ppo.update_epochs=1',
       '--config.ppo.num_envs=2', f'--workdir={workdir}'],
      capture_output=True, text=True, cwd=tmp_path, check=False,
      env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-3000:]
  with open(workdir / 'report.json') as f:
    rows = {r['method']: r for r in json.load(f)['results']}
  ppo, shaping = (('ppo', 'shaping') if architecture == 'mlp' else
                  ('ppo_transformer', 'shaping@transformer'))
  assert set(rows) == {ppo, 'modular_finetune_smp', shaping}
  assert rows[ppo]['source_sha256'] == {}
  assert len(rows[shaping]['source_sha256']) == 8
  assert len(rows['modular_finetune_smp']['source_sha256']) == 8
  # The pretrained network it started from, by SHA-256, as models.json has it.
  index = pretrain.read_index(shipped.PRETRAINED_DIR)
  assert rows['modular_finetune_smp']['pretrained_sha256'] == {
      'ladder_smp.pt': index['ladder_smp.pt']['sha256']}
  assert 'pretrained_sha256' not in rows[ppo]
  with open(workdir / 'config.json') as f:
    assert json.load(f)['ppo']['architecture'] == architecture


def test_the_shipped_pretrained_models_are_what_models_json_says():
  directory = shipped.PRETRAINED_DIR
  index = pretrain.read_index(directory)
  assert sorted(index) == ['ladder_smp.pt', 'ladder_smp_ppo.pt',
                           'ladder_transformer.pt', 'paper_smp.pt',
                           'paper_transformer.pt']
  source_sha = {t: file_sha256(baselines.source_path(t))
             for t in ('reacher2/G1', 'reacher2/G2', 'reacher2/G3',
                       'reacher2/G4', 'insert3/g', 'insert3/g_prime',
                       'insert4/g', 'insert4/g_prime')}
  for name, entry in index.items():
    path = os.path.join(directory, name)
    assert file_sha256(path) == entry['sha256'], name
    payload = pretrain.load_model(path)
    assert payload['config']['architecture'] == entry['architecture']
    tasks = [t['task'] for t in entry['trained_on']]
    assert len(tasks) == (8 if name.startswith('ladder') else 4)
    for t in entry['trained_on']:
      # Distilled from the shipped source models; route (b) read none.
      want = None if entry['route'] == 'ppo' else source_sha[t['task']]
      assert t['source_sha256'] == want, (name, t)
    assert entry['route'] == ('ppo' if name.endswith('_ppo.pt')
                              else 'distill')
    # Its own tasks' success, as measured when it was written.
    assert set(entry['success']) == set(tasks)
    assert payload['quality'] == entry['success']


@pytest.mark.parametrize('method', ['apgt', 'ptf', 'kickstart', 'distill',
                                    'shaping'])
def test_every_agent_built_on_ppo_trains_a_modular_network(method):
  from tests.test_baselines_agents import _sources  # pylint: disable=import-outside-toplevel
  venv = hetero_suite.VectorEnv.for_seeds('reacher3', 'g', [0, 1], 2)
  agent = agents.make(method, ARMS[3], [0, 1],
                      dict(SMALL, architecture='smp'), sources=_sources())

  def named():
    return dict([(f'actor.{k}', p) for k, p in agent.actor.named_parameters()]
                + [(f'critic.{k}', p) for k, p in
                   agent.critic.named_parameters()]
                + [('log_std', agent.log_std)])

  before = {k: p.detach().clone() for k, p in named().items()}
  loop.train(agent, venv, 2, episodes=2, max_env_steps=48)
  assert (agent.num_updates >= 2).all()
  assert agent.obs_norm.mean.shape == (2, 7)
  # Every tensor of both networks, and the shared log std, learns in every
  # run: f_up, f_down, the message head (3 links send messages) and the
  # output head all reach the loss, and none is frozen by these methods.
  # (One moved tensor would pass a network whose messages never learn.)
  unmoved = [f'{k}[run {r}]' for k, p in named().items() for r in range(2)
             if torch.equal(p[r], before[k][r])]
  assert not unmoved, unmoved


def test_multi_morphology_ppo_trains_one_network_on_every_task():
  # Route (b): two tasks of other link counts, two rounds of one update
  # each; one network, its normaliser pooling both tasks' observations.
  cfg = dict(SMALL, rollout_length=64)
  state, log_std, history = pretrain.multi_morphology_ppo(
      'smp', ['reacher2/G1', 'insert3/g'], 2, cfg, seed=3)
  assert history.shape == (2, 2)
  assert np.isfinite(log_std)
  fresh = architectures.resolve('smp').network(
      [torch.Generator().manual_seed(3)], ARMS[2], 'actor', 2, 0.01,
      PPOConfig(**cfg, architecture='smp'))
  assert any(not torch.equal(state['actor'][k], v)
             for k, v in fresh.state_dict().items())
  # Both tasks' steps were folded in: 2 rounds x 2 tasks x 2 envs x 64
  # steps, times the dims of each feature (joint_cos: 2 links, then 3).
  count = state['obs_norm']['count'].numpy()[0]
  np.testing.assert_allclose(count[0], 2 * 2 * 64 * (2 + 3) + 1e-4)
  np.testing.assert_allclose(count[2], 2 * 2 * 64 * 2 + 1e-4)  # goal/x

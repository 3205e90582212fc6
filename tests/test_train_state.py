"""Mid-job checkpoints: a job stopped at an update and resumed in a fresh
process (a fresh agent and VectorEnv, the state read back with
`torch.load(weights_only=True)`) ends bit for bit as the job that ran
through, for every shipped agent; the VectorEnv's state alone over resets;
and the encode helpers by hand.
"""

import os

import numpy as np
import pytest
import torch

import agents
import baselines
import hetero_suite
from agents import checkpoint
from agents import core
from agents import loop
from agents import networks
from agents import train_state
from agents.normalizer import RunningNormalizer
from launch.scoring import shipped

SOURCES = [(t, baselines.source_path(t)) for t in baselines.SOURCE_TASKS]
SMALL = {'num_envs': 2, 'rollout_length': 16, 'update_epochs': 2,
         'num_minibatches': 2}
# The authors' loop: one env per run, one step per segment.
SEGMENTS = {'loop': 'segments', 'num_envs': 1, 'rollout_length': 16,
            'update_epochs': 1, 'num_minibatches': 1}
# 20 control steps an episode: several resets within a tiny budget.
SHORT = 0.4


class _Stop(Exception):
  """Stands for the job being killed right after its checkpoint."""


def _warm_start(agent, source_id='reacher2/G1'):
  """Every run starts from a shipped source's networks (same dims), so that
  it reaches the goal and the runs' episodes (and segments) end at their
  own times."""
  state = checkpoint.load(baselines.source_path(source_id))['state']
  runs = agent.num_seeds

  def tiled(x):
    return x.expand(runs, *x.shape[1:]).clone()

  agent.load_state_dict({
      'actor': {k: tiled(v) for k, v in state['actor'].items()},
      'critic': {k: tiled(v) for k, v in state['critic'].items()},
      'log_std': tiled(state['log_std']),
      'obs_norm': {k: tiled(v) for k, v in state['obs_norm'].items()},
      'num_updates': torch.zeros(runs, dtype=torch.int64)})


def _builder(method, task='reacher3/g', seeds=(0, 1), config=None,
             time_limit=SHORT, warm_start=False, **kwargs):
  """A function that builds a fresh (venv, agent), as a resumed job does."""
  config = config or SMALL

  def build():
    domain, goal = task.split('/')
    venv = hetero_suite.VectorEnv.for_seeds(
        domain, goal, seeds, config['num_envs'],
        task_kwargs={'time_limit': time_limit})
    info = agents.TaskInfo(task, venv.state_spec.names,
                           venv.action_spec.names)
    agent = agents.make(method, info, seeds, config, **kwargs)
    if warm_start:
      _warm_start(agent)
    return venv, agent
  build.num_seeds = len(seeds)
  return build


def _assert_same(a, b, where='state'):
  """Exact equality of two trees (NaN equal to NaN where both have it)."""
  if isinstance(a, dict):
    assert isinstance(b, dict) and set(a) == set(b), where
    for k in a:
      _assert_same(a[k], b[k], f'{where}[{k!r}]')
  elif isinstance(a, (list, tuple)):
    assert type(a) is type(b) and len(a) == len(b), where
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
      _assert_same(x, y, f'{where}[{i}]')
  elif isinstance(a, torch.Tensor):
    assert isinstance(b, torch.Tensor) and a.dtype == b.dtype, where
    assert a.shape == b.shape, where
    if a.is_floating_point():
      assert torch.equal(a.isnan(), b.isnan()), where
      a, b = torch.nan_to_num(a), torch.nan_to_num(b)
    assert torch.equal(a, b), where
  elif isinstance(a, np.ndarray):
    assert isinstance(b, np.ndarray) and a.dtype == b.dtype, where
    assert np.array_equal(a, b, equal_nan=a.dtype.kind in 'fc'), where
  else:
    assert a == b, where


def _check_resumes(build, budget, stop_at, budget_unit='episodes',
                   at_stop=None, tmp_path=None):
  """Runs a job through, and again stopped at its `stop_at`-th checkpoint
  and resumed from the file in a fresh agent and venv; asserts both end
  bit for bit alike. `at_stop(agent, venv)` checks where the stop fell."""
  runs = build.num_seeds
  want, got = [], []  # Every update's metrics, as the launcher records them.
  venv, agent = build()
  through = loop.train(agent, venv, runs, budget, budget_unit=budget_unit,
                       on_update=lambda m, d: want.append((m, d)))

  stopped_venv, stopped = build()
  path = os.path.join(tmp_path, 'job.pt')

  def on_checkpoint(loop_state):
    if len(got) == stop_at:
      if at_stop is not None:
        at_stop(stopped, stopped_venv)
      torch.save({'agent': stopped.train_state(),
                  'env': train_state.encode(stopped_venv.get_state()),
                  'loop': loop_state()}, path)
      raise _Stop

  with pytest.raises(_Stop):
    loop.train(stopped, stopped_venv, runs, budget, budget_unit=budget_unit,
               on_update=lambda m, d: got.append((m, d)),
               on_checkpoint=on_checkpoint)
  saved = torch.load(path, weights_only=True)
  resumed_venv, resumed = build()
  resumed.load_train_state(saved['agent'])
  resumed_venv.set_state(train_state.decode(saved['env']))
  log = loop.train(resumed, resumed_venv, runs, budget,
                   budget_unit=budget_unit,
                   on_update=lambda m, d: got.append((m, d)),
                   resume=saved['loop'])

  for field in ('returns', 'success', 'lengths', 'env_steps'):
    a, b = getattr(through, field), getattr(log, field)
    assert a.dtype == b.dtype and np.array_equal(a, b), field
  _assert_same(want, got, 'metrics')
  _assert_same(agent.state_dict(), resumed.state_dict(), 'state_dict')
  # Beyond the model: every RNG, buffer and counter, and the envs.
  _assert_same(agent.train_state(), resumed.train_state(), 'train_state')
  _assert_same(venv.get_state(), resumed_venv.get_state(), 'venv')


def _mid_episode(agent, venv):
  del agent
  assert (venv.get_state()['buffers']['steps'] > 0).any()


RESUMES = {
    # name: (builder, budget, stop_at, budget_unit, at_stop)
    'ppo': (_builder('ppo'), 6, 2, 'episodes', _mid_episode),
    'apgt': (_builder('apgt', sources=SOURCES, alpha=0.5,
                      options={'archive_size': 40}), 6, 2, 'episodes',
             _mid_episode),
    # A small replay memory, which wraps; target copies every 2 updates.
    'ptf': (_builder('ptf', sources=SOURCES, options={
        'learning_starts': 10, 'memory_size': 48,
        'target_update_every': 2}), 6, 2, 'episodes', _mid_episode),
    'ppo_smp': (_builder('ppo', architecture='smp'), 4, 1, 'episodes',
                _mid_episode),
    'modular_finetune': (_builder('modular_finetune', sources=SOURCES,
                                  pretrained_dir=shipped.PRETRAINED_DIR,
                                  architecture='smp'), 4, 1, 'episodes',
                         _mid_episode),
    'modular_critic': (_builder('modular_critic', sources=SOURCES,
                                pretrained_dir=shipped.PRETRAINED_DIR,
                                architecture='smp'), 4, 1, 'episodes',
                       _mid_episode),
    'kickstart': (_builder('kickstart', sources=SOURCES), 6, 2, 'episodes',
                  _mid_episode),
    'shaping': (_builder('shaping', sources=SOURCES), 6, 2, 'episodes',
                _mid_episode),
    'distill': (_builder('distill', sources=SOURCES), 6, 2, 'episodes',
                _mid_episode),
    # The source's policy reaches the goal: the runs' episodes end at their
    # own times, and the stop falls after run 1 is frozen, run 0 not.
    'finetune': (_builder('finetune', sources=SOURCES, time_limit=2.0,
                          options={'source': 'reacher2/G1'}), 3, 6,
                 'episodes', None),
    # The selection and surgery at the first update (Adam's moments
    # cleared), before the stop.
    'finetune_selected': (_builder('finetune', sources=SOURCES), 6, 2,
                          'episodes', _mid_episode),
    'source_policy': (_builder('source_policy', sources=SOURCES), 6, 2,
                      'episodes', _mid_episode),
    # The segments loop, counted in updates, warm-started so that runs
    # update at their own times: the stop falls with part-filled segments,
    # one run frozen, updates pending their episode's end.
    'segments_updates': (_builder('apgt', task='reacher2/g', seeds=(0, 1, 2),
                                  config=SEGMENTS, time_limit=2.0,
                                  warm_start=True, sources=SOURCES,
                                  options={'archive_size': 24}),
                         8, 19, 'updates', None),
    'rollout_updates': (_builder('ppo', config=dict(SMALL, num_envs=1),
                                 time_limit=2.0), 3, 4, 'updates',
                        _mid_episode),
}


def _finetune_stop(agent, venv):
  _mid_episode(agent, venv)
  assert agent.frozen.tolist() == [False, True]


def _segments_stop(agent, venv):
  _mid_episode(agent, venv)
  assert agent.frozen.any() and not agent.frozen.all()
  assert (agent._seg_len > 0).any()  # pylint: disable=protected-access


@pytest.mark.parametrize('name', sorted(RESUMES))
def test_a_stopped_job_resumes_bit_for_bit(name, tmp_path):
  build, budget, stop_at, unit, at_stop = RESUMES[name]
  at_stop = {'finetune': _finetune_stop,
             'segments_updates': _segments_stop}.get(name, at_stop)
  _check_resumes(build, budget, stop_at, unit, at_stop, tmp_path)


def test_modular_zeroshot_resumes(tmp_path):
  # The shipped pretrained model, named; zero-shot learns nothing, but its
  # steps toward the next (empty) update and the envs must carry on.
  path = os.path.join(shipped.PRETRAINED_DIR, 'paper_smp.pt')
  build = _builder('modular_zeroshot', sources=SOURCES, architecture='smp',
                   options={'pretrained': path})
  _check_resumes(build, 4, 2, 'episodes', _mid_episode, tmp_path)


# -- which agents can resume -------------------------------------------------


class _PluginPPO(agents.PPO):
  """A plug-in built on PPO: it inherits the pair."""


class _Minimal(core.Agent):
  """A plug-in implementing `core.Agent` alone."""

  num_seeds = 1

  def act(self, obs):
    return np.zeros(obs.shape[:2] + (1,))

  def observe(self, transition):
    del transition

  def update(self):
    return None

  def save(self, path):
    del path

  def restore(self, path):
    del path


def test_resumable_tells_agents_with_the_pair():
  info = agents.TaskInfo('reacher2/g', ('a', 'b'), ('motor/0',))
  assert core.resumable(_PluginPPO(info, [0], SMALL))
  assert not core.resumable(_Minimal())
  # Not declared on the base class: a plug-in without it is detectable.
  assert not hasattr(core.Agent, 'train_state')


def test_states_of_another_job_are_refused():
  venv, agent = _builder('ppo')()
  states = []
  loop.train(agent, venv, 2, 2, on_checkpoint=lambda s: states.append(s()))
  _, other = _builder('ppo', seeds=(0, 5))()
  with pytest.raises(ValueError, match=r'seeds \[0, 1\] \(this agent: '
                     r'\[0, 5\]\)'):
    other.load_train_state(agent.train_state())
  venv, agent = _builder('ppo')()
  with pytest.raises(ValueError, match=r'budget 2 \(this call: 3\)'):
    loop.train(agent, venv, 2, 3, resume=states[0])


# -- the VectorEnv alone -------------------------------------------------------


@pytest.mark.parametrize('task', ['reacher3/g', 'insert4/g',
                                  'reacher3/random', 'insert4/random'])
def test_vector_env_state_steps_on_bit_for_bit(task, tmp_path):
  domain, goal = task.split('/')
  kwargs = {'time_limit': 0.2}  # 10 steps: many resets.

  def make():
    return hetero_suite.VectorEnv.for_seeds(domain, goal, [0, 1], 2,
                                            task_kwargs=kwargs)

  env = make()
  actions = np.random.default_rng(0).uniform(-1, 1, (55, 4, env.act_dim))
  env.reset()
  for a in actions[:15]:  # The stop: mid-episode.
    env.step(a)
  torch.save(train_state.encode(env.get_state()), tmp_path / 'env.pt')
  other = make()
  other.set_state(train_state.decode(
      torch.load(tmp_path / 'env.pt', weights_only=True)))
  ends = 0
  for a in actions[15:]:
    got, want = other.step(a), env.step(a)
    for x, y in zip(got[:4], want[:4], strict=True):
      assert np.array_equal(x, y)
    for key in want[4]:
      assert np.array_equal(got[4][key], want[4][key], equal_nan=True), key
    ends += int((want[2] | want[3]).sum())
  assert ends >= 12  # Across several resets (new goals on `random`).
  _assert_same(other.get_state(), env.get_state())
  assert other.sub_env(3).task.goal == env.sub_env(3).task.goal


def test_vector_env_refuses_another_env_in_one_line():
  state = hetero_suite.VectorEnv.for_seeds('reacher3', 'g', [0], 2).get_state()
  other = hetero_suite.VectorEnv.for_seeds('insert4', 'g', [0], 3)
  with pytest.raises(ValueError, match=r"task 'reacher3/g' \(this env: "
                     r"'insert4/g'\), num_envs 2 \(this env: 3\)") as err:
    other.set_state(state)
  assert '\n' not in str(err.value)


# -- the encode helpers ---------------------------------------------------------


def _has_numpy(tree):
  if isinstance(tree, dict):
    return any(_has_numpy(v) for v in tree.values())
  if isinstance(tree, (list, tuple)):
    return any(_has_numpy(v) for v in tree)
  return isinstance(tree, (np.ndarray, np.generic))


def test_encode_round_trips_through_weights_only(tmp_path):
  path = tmp_path / 'tree.pt'
  torch.save(np.zeros(2), path)
  with pytest.raises(Exception, match='Weights only load failed'):
    torch.load(path, weights_only=True)  # Why `encode` exists.
  pcg = np.random.default_rng(7)
  pcg.random(3)
  tree = {
      'f64': np.array([[1.5, -2.0], [np.nan, 3.0]]),
      'f32': np.array([0.1], dtype=np.float32),
      'i64': np.arange(3),
      'u32': np.array([1, 2 ** 32 - 1], dtype=np.uint32),
      'bool': np.array([True, False, True]),
      'empty': np.zeros((0, 3)),
      'view': np.arange(12).reshape(3, 4)[:, ::2],    # Not contiguous.
      'np_float': np.float64(0.25), 'np_int': np.int64(-3),
      'np_bool': np.bool_(True),
      'tensor': torch.arange(4.0),
      'big': 2 ** 127 + 1, 'negative_big': -(2 ** 100),
      'plain': [None, True, 1, 2.5, 'x', (1, (2,))],
      3: 'an int key',
      'pcg64': pcg.bit_generator.state,
      'mt19937': np.random.RandomState(7).get_state(legacy=False),
  }
  encoded = train_state.encode(tree)
  assert not _has_numpy(encoded)
  tree['f64'][0, 0] = 99.0  # `encode` copied.
  torch.save(encoded, path)
  back = train_state.decode(torch.load(path, weights_only=True))
  tree['f64'][0, 0] = 1.5
  for key in ('f64', 'f32', 'i64', 'u32', 'bool', 'empty', 'view'):
    assert back[key].dtype == tree[key].dtype, key
    assert np.array_equal(back[key], tree[key], equal_nan=True), key
  assert back['u32'][1] == 2 ** 32 - 1
  assert back['bool'].tolist() == [True, False, True]
  for key in ('np_float', 'np_int', 'np_bool'):
    assert type(back[key]) is type(tree[key]) and back[key] == tree[key]
  assert torch.equal(back['tensor'], tree['tensor'])
  assert back['big'] == 2 ** 127 + 1 and back['negative_big'] == -(2 ** 100)
  assert back['plain'] == [None, True, 1, 2.5, 'x', (1, (2,))]
  assert type(back['plain'][5][1]) is tuple and back[3] == 'an int key'
  # The generators' states set back: the same draws.
  again = np.random.default_rng()
  again.bit_generator.state = back['pcg64']
  assert np.array_equal(again.random(5), pcg.random(5))
  legacy = np.random.RandomState()
  legacy.set_state(back['mt19937'])
  assert np.array_equal(legacy.uniform(size=5),
                        np.random.RandomState(7).uniform(size=5))


class _Box:
  """A part reached by a dotted name."""

  def __init__(self):
    self.value = np.zeros(2)


class _Toy:
  """One of every kind of attribute an agent holds."""

  def __init__(self, seed):
    torch.manual_seed(seed)  # nn.Linear's own init, unlike the agents'.
    self.net = torch.nn.Linear(3, 2)
    self.log_std = torch.nn.Parameter(torch.zeros(2))
    self.optimizer = torch.optim.Adam(
        list(self.net.parameters()) + [self.log_std], lr=0.1, foreach=True)
    self.per_run = torch.nn.Parameter(torch.ones(2, 3))
    self.run_adam = networks.RunAdam([self.per_run], 0.1)
    self.generators = [torch.Generator().manual_seed(seed + k)
                       for k in range(2)]
    self.rng = np.random.default_rng(seed)
    self.legacy = np.random.RandomState(seed)
    self.norm = RunningNormalizer(2, 3)
    self.frozen = np.zeros(2, dtype=bool)
    self.count = 0
    self.last = None
    self.box = _Box()

  NAMES = ('net', 'log_std', 'optimizer', 'per_run', 'run_adam',
           'generators', 'rng', 'legacy', 'norm', 'frozen', 'count', 'last',
           'box.value')

  def step(self):
    """One step that draws from every RNG and moves every state."""
    noise = torch.stack([torch.randn(3, generator=g)
                         for g in self.generators])
    x = noise + torch.as_tensor(self.rng.normal(size=3), dtype=torch.float32)
    loss = (self.net(x) * self.log_std.exp()).pow(2).sum()
    loss = loss + (self.per_run * x).sum() * self.legacy.uniform()
    self.optimizer.zero_grad()
    self.run_adam.zero_grad()
    loss.backward()
    self.optimizer.step()
    self.run_adam.step(torch.as_tensor(~self.frozen))
    self.norm.update(x.double().numpy()[:, None].repeat(2, 1))
    self.frozen[self.count % 2] = True
    self.count += 1
    self.last = x.detach().numpy().copy()
    self.box.value = self.box.value + 1
    return loss.item()


def test_capture_and_apply_restore_every_kind_in_place(tmp_path):
  toy = _Toy(0)
  for _ in range(3):
    toy.step()
  torch.save(train_state.capture(toy, _Toy.NAMES), tmp_path / 'toy.pt')
  fresh = _Toy(1)
  params = fresh.optimizer.param_groups[0]['params']
  train_state.apply(fresh, _Toy.NAMES,
                    torch.load(tmp_path / 'toy.pt', weights_only=True))
  # In place: the optimiser still steps the module's own parameters.
  assert params[0] is fresh.net.weight and params[2] is fresh.log_std
  assert fresh.run_adam.parameters[0] is fresh.per_run
  assert fresh.count == 3 and fresh.frozen.dtype == bool
  np.testing.assert_array_equal(fresh.box.value, [3.0, 3.0])
  for _ in range(3):
    assert fresh.step() == toy.step()
  _assert_same(train_state.capture(fresh, _Toy.NAMES),
               train_state.capture(toy, _Toy.NAMES))


def test_what_cannot_be_saved_is_named():
  toy = _Toy(0)
  toy.thing = object()
  with pytest.raises(ValueError, match=r"_Toy.thing: cannot encode a object"):
    train_state.capture(toy, ('thing',))
  toy.text = np.array(['a'])
  with pytest.raises(ValueError, match=r'_Toy.text: .*dtype <U1'):
    train_state.capture(toy, ('text',))
  with pytest.raises(ValueError, match=r"_Toy has no attribute 'nope'"):
    train_state.capture(toy, ('nope',))
  state = train_state.capture(toy, ('log_std',))
  toy.log_std = torch.nn.Parameter(torch.zeros(3))
  with pytest.raises(ValueError, match=r'_Toy.log_std does not fit'):
    train_state.apply(toy, ('log_std',), state)
  with pytest.raises(ValueError, match=r"missing \['net'\]"):
    train_state.apply(toy, ('log_std', 'net'), state)

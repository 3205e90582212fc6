"""A row is its method and its network: names with `@`, the sweep's
`ppo.architecture` named into every method, the control networks, the
board's "vs PPO on the same network" and cost columns, and a plugged-in
network's row and refusal from a user's folder."""

import json
import os
import subprocess
import sys

import pytest
import torch

import agents
import baselines
from agents import architectures
from agents.normalizer import FeatureNormalizer
from agents.normalizer import RunningNormalizer
from configs import tier as tier_config
from launch.sweep import experiment as experiment_lib
from launch.scoring import board as board_lib
from launch.scoring import board_plots
from launch.scoring import board_render
from launch.sweep import methods
from launch.scoring import names
from tests.test_leaderboard import LADDER
from tests.test_leaderboard import _report
from tests.test_leaderboard import _twenty

SMALL = dict(hidden=8, num_layers=2, num_envs=2, rollout_length=16,
             update_epochs=1, num_minibatches=2)
# -- names ---------------------------------------------------------------------

@pytest.mark.parametrize('name, base, network', [
    ('ppo', 'ppo', 'mlp'), ('apgt_a0.5@smp', 'apgt_a0.5', 'smp'),
    ('ppo_smp', 'ppo_smp', 'smp'),
    ('modular_finetune_transformer', 'modular_finetune_transformer',
     'transformer'), ('modular_critic', 'modular_critic', 'smp'),
    ('ppo@mynet:DeepSets', 'ppo', 'mynet:DeepSets'),
    ('kickstart:Kickstart', 'kickstart:Kickstart', 'mlp')])
def test_split(name, base, network):
  assert names.split(name) == (base, network)


@pytest.mark.parametrize('name, ppo', [
    ('apgt_a0.5', 'ppo'), ('apgt_a0.5@smp', 'ppo_smp'),
    ('shaping@transformer', 'ppo_transformer'),
    ('modular_critic_smp', 'ppo_smp'), ('ppo_smp', 'ppo_smp'),
    ('ppo@mlp_featnorm', 'ppo@mlp_featnorm'),
    ('apgt_a0.25@mynet:DeepSets', 'ppo@mynet:DeepSets')])
def test_same_network_ppo(name, ppo):
  assert names.same_network_ppo(name) == ppo


def test_command_flags_keep_the_network():
  assert names.command_flags('apgt_a0.5') == ['--config.methods=apgt_a0.5']
  assert names.command_flags('ppo_smp') == ['--config.methods=ppo_smp']
  assert names.command_flags('ppo@mynet:DeepSets') == [
      '--config.ppo.architecture=mynet:DeepSets', '--config.methods=ppo']


# -- resolving a name with the sweep's network ----------------------------------

@pytest.mark.parametrize('given, architecture, name, agent, network', [
    ('ppo', None, 'ppo', 'ppo', 'mlp'),
    ('ppo', 'mlp', 'ppo', 'ppo', 'mlp'),
    # ppo on a modular network keeps the modular family's name.
    ('ppo', 'smp', 'ppo_smp', 'ppo', 'smp'),
    ('ppo@transformer', None, 'ppo_transformer', 'ppo', 'transformer'),
    ('apgt_a0.5', 'smp', 'apgt_a0.5@smp', 'apgt', 'smp'),
    # A name's own network wins over the sweep's.
    ('apgt_a0.5@smp', 'transformer', 'apgt_a0.5@smp', 'apgt', 'smp'),
    ('ppo_smp', 'transformer', 'ppo_smp', 'ppo', 'smp'),
    ('modular_finetune_smp', 'transformer', 'modular_finetune_smp',
     'modular_finetune', 'smp'),
    # `@mlp` is the default network, so the bare name.
    ('ppo@mlp', 'smp', 'ppo', 'ppo', 'mlp'),
    ('shaping@mlp', None, 'shaping', 'shaping', 'mlp'),
    ('ppo@mlp_featnorm', None, 'ppo@mlp_featnorm', 'ppo', 'mlp_featnorm'),
    ('kickstart', 'mynet:Net', 'kickstart@mynet:Net', 'kickstart',
     'mynet:Net'),
    ('modular_critic_transformer', None, 'modular_critic_transformer',
     'modular_critic', 'transformer')])
def test_parse_names_the_network(given, architecture, name, agent, network):
  method = methods.parse(given, architecture)
  assert (method.name, method.agent, method.network) == (name, agent,
                                                         network)
  if agent == 'ppo' and network != 'mlp':
    assert method.kwargs == {'architecture': network}
  # Parsing the name again gives the same method: the name is the identity.
  assert methods.parse(method.name) == method


@pytest.mark.parametrize('given, match', [
    ('ppo_smp@transformer', 'ppo_smp trains its own network'),
    ('modular_zeroshot@smp', 'modular_zeroshot trains its own network'),
    ('apgt_a0.5@smpp', "Method 'apgt_a0.5@smpp'.*did you mean smp"),
    ('apgt_a0.5@', 'PPOConfig.architecture must be one of'),
    ('ppoo@smp', 'did you mean ppo')])
def test_parse_refuses_in_one_line(given, match):
  with pytest.raises(ValueError, match=match) as err:
    methods.parse(given)
  assert '\n' not in str(err.value)


def test_a_sweep_names_each_method_once():
  config = tier_config.get_config('paper')
  config.methods = 'ppo_smp,ppo@smp'
  with pytest.raises(ValueError, match='methods names ppo_smp twice'):
    experiment_lib.build(config)
  config.methods = 'apgt_a0.5,ppo'
  config.ppo.architecture = 'smp'
  experiment = experiment_lib.build(config)
  assert [m.name for m in experiment.methods] == ['apgt_a0.5@smp', 'ppo_smp']
  keys = {j.key for j in experiment.pending_jobs(set())}
  assert 'insert4_g__apgt_a0.5@smp__s0-19' in keys


def test_an_smp_job_is_estimated_costlier_than_its_mlp_twin():
  config = tier_config.get_config('paper')
  config.methods = 'apgt_a0.5,apgt_a0.5@smp'
  experiment = experiment_lib.build(config)
  mlp, smp = (experiment.job('reacher3/g', m, (0, 1))
              for m in ('apgt_a0.5', 'apgt_a0.5@smp'))
  assert smp.estimated_cost > 5 * mlp.estimated_cost


# -- the control networks ----------------------------------------------------------

def test_controls_differ_from_the_mlp_in_their_one_choice_alone():
  from tests.test_modular import ARMS  # pylint: disable=import-outside-toplevel
  arm = ARMS[3]  # reacher3/g: 3 torques.
  mlp = agents.make('ppo', arm, [0, 1], SMALL)
  feat = agents.make('ppo', arm, [0, 1], dict(SMALL,
                                              architecture='mlp_featnorm'))
  std = agents.make('ppo', arm, [0, 1], dict(SMALL,
                                             architecture='mlp_sharedstd'))
  both = agents.make('ppo', arm, [0, 1],
                     dict(SMALL, architecture='mlp_featnorm_sharedstd'))
  # The networks are Table II's MLP, initialised bit for bit as `mlp`'s.
  for agent in (feat, std, both):
    for a, b in zip(agent.actor.parameters(), mlp.actor.parameters(),
                    strict=True):
      assert torch.equal(a, b)
  # The normaliser: per dim for mlp and mlp_sharedstd; per feature, fewer
  # than the dims (a link feature's dims share one), for the other two.
  assert type(mlp.obs_norm) is RunningNormalizer
  assert type(std.obs_norm) is RunningNormalizer
  assert isinstance(feat.obs_norm, FeatureNormalizer)
  assert isinstance(both.obs_norm, FeatureNormalizer)
  assert feat.obs_norm.mean.shape[1] < arm.obs_dim
  # The log std: one per action dim, or one for all.
  assert mlp.log_std.shape[-1] == 3 and feat.log_std.shape[-1] == 3
  assert std.log_std.shape[-1] == 1 and both.log_std.shape[-1] == 1
  z = torch.zeros(2, 4, arm.obs_dim)
  _, log_std = std.distribution(z)
  assert log_std.shape[-1] == 3  # Expanded over the action dims.
  assert architectures.resolve('mlp_sharedstd').shared_log_std


# -- the board ------------------------------------------------------------------------

def test_the_board_judges_each_row_against_ppo_on_its_network(tmp_path):
  shift = {'ppo': 0.0, 'apgt_a0.5': 0.05, 'ppo_smp': 0.2,
           'apgt_a0.5@smp': 0.15, 'ppo@mlp_featnorm': 0.03}
  finals = {m: _twenty(0.4 + d) for m, d in shift.items()}
  path = _report(tmp_path / 'r.json', finals)
  board = board_lib.build([path], reference=[True])[0]
  rows = {r['method']: r for r in board['rows']}
  same = rows['apgt_a0.5@smp']['vs_same_network']
  assert same['reference'] == 'ppo_smp' and same['paired']
  # A constant shift, paired: the interval is the point (-0.05).
  assert same['difference'] == pytest.approx([-0.05] * 3, abs=1e-9)
  assert rows['apgt_a0.5']['vs_same_network']['reference'] == 'ppo'
  assert rows['apgt_a0.5']['vs_same_network']['difference'][0] == (
      pytest.approx(0.05))
  # PPO on a network is that network's reference; its own cell says so.
  for m in ('ppo', 'ppo_smp', 'ppo@mlp_featnorm'):
    assert rows[m]['vs_same_network'] is None
  text = board_render.markdown([board])
  assert '-0.050 [-0.050, -0.050] vs ppo_smp' in text
  assert '| reference |' in text
  assert rows['apgt_a0.5@smp']['network'] == 'smp'


def test_the_board_says_why_weight_surgery_has_no_modular_row(tmp_path):
  finals = {m: _twenty(0.5) for m in ('ppo', 'finetune', 'ppo_smp')}
  board = board_lib.build([_report(tmp_path / 'r.json', finals)],
                            reference=[True])[0]
  text = board_render.markdown([board])
  assert 'No row of finetune on smp: it transplants' in text
  # Without a modular row there is nothing to explain.
  finals = {m: _twenty(0.5) for m in ('ppo', 'finetune')}
  board = board_lib.build([_report(tmp_path / 's.json', finals)],
                            reference=[True])[0]
  assert 'No row of finetune' not in board_render.markdown([board])


def test_the_board_says_which_target_a_row_was_chosen_on(tmp_path):
  finals = {m: _twenty(0.5) for m in ('ppo', 'ppo_smp', 'modular_critic_smp')}
  board = board_lib.build([_report(tmp_path / 'r.json', finals)],
                            reference=[True])[0]
  text = board_render.markdown([board])
  line, = [x for x in text.splitlines() if x.startswith('modular_critic_smp ')]
  assert line.startswith('modular_critic_smp was chosen on reacher4/g')
  # Only a row on the board gets the line.
  finals = {m: _twenty(0.5) for m in ('ppo', 'ppo_smp')}
  board = board_lib.build([_report(tmp_path / 's.json', finals)],
                            reference=[True])[0]
  assert 'was chosen on' not in board_render.markdown([board])


def test_cost_ratio_and_pareto_front(tmp_path):
  path = tmp_path / 'cost.json'
  path.write_text(json.dumps({'tiers': {'ladder': {
      'ppo': {'ratio': 1.0}, 'ppo_smp': {'ratio': 6.5}}}}))
  assert board_lib.cost_ratio('ladder', 'ppo_smp', str(path)) == 6.5
  assert board_lib.cost_ratio('ladder', 'shaping', str(path)) is None
  assert board_lib.cost_ratio('paper', 'ppo', str(path)) is None
  # (cost, success): the cheapest is on the front; a dearer and worse one
  # is not; a dearer and better one is; a tie in cost keeps the better.
  points = [(1.0, 0.3), (2.0, 0.2), (3.0, 0.5), (3.0, 0.4), (10.0, 0.6)]
  assert board_lib.pareto_front(points) == [0, 2, 4]


def test_a_plugged_in_network_gets_its_own_row_and_command(tmp_path):
  """The issue's trial: a network by import path at a tiny budget, from a
  user's folder, is a row named by its network; unranked, the refusal's
  command keeps the network; ranked without the budget check, its row is
  judged against PPO on its own network."""
  (tmp_path / 'mynet.py').write_text(
      '"""An MLP by another name."""\n'
      'from agents.architectures import MLP\n\n\n'
      'class DeepSets(MLP):\n  name = "deepsets"\n')
  env = dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=str(tmp_path))
  small = ['--config.num_seeds=2', '--config.episodes=5',
           '--config.ppo.rollout_length=16',
           '--config.ppo.update_epochs=1', '--config.ppo.num_envs=2']
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/tier.py:ladder',
       '--config.ppo.architecture=mynet:DeepSets', '--config.methods=ppo',
       '--workdir=w'] + small, cwd=tmp_path, env=env, capture_output=True,
      text=True, check=False)
  assert proc.returncode == 0, proc.stderr[-3000:]
  with open(tmp_path / 'w' / 'report.json') as f:
    report = json.load(f)
  assert {r['method'] for r in report['results']} == {'ppo@mynet:DeepSets'}
  assert os.path.exists(tmp_path / 'w' / 'runs' /
                        'insert5_g__ppo@mynet-DeepSets__s0-1.json')
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.leaderboard', '--references', 'w',
       '--out=board'], cwd=tmp_path, env=env, capture_output=True, text=True,
      check=False)
  assert proc.returncode == 0, proc.stderr[-3000:]
  line = next(x for x in proc.stdout.splitlines()
              if x.startswith('  ppo@mynet:DeepSets: not ranked'))
  assert ('--config.ppo.architecture=mynet:DeepSets --config.methods=ppo '
          '(with your own overrides)') in line
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.leaderboard', '--references', 'w',
       '--out=board', '--nobudget_check'], cwd=tmp_path, env=env,
      capture_output=True, text=True, check=False)
  assert proc.returncode == 0, proc.stderr[-3000:]
  assert 'ppo@mynet:DeepSets: rank' in proc.stdout
  data = json.loads((tmp_path / 'board' / 'leaderboard.json').read_text())
  ladder = next(b for b in data['boards'] if b['tier'] == 'ladder')
  row = next(r for r in ladder['rows'] if r['method'] == 'ppo@mynet:DeepSets')
  assert row['network'] == 'mynet:DeepSets' and row['yours']
  # It is PPO on its own network: the reference of that network.
  assert row['vs_same_network'] is None
  assert 'ppo@mynet:DeepSets' in (tmp_path / 'board' /
                                  'leaderboard.md').read_text()
  assert set(LADDER) <= set(ladder['targets'])


def test_like_for_like_judges_a_network_against_both_ppos():
  from launch.scoring import compare  # pylint: disable=import-outside-toplevel
  hint = compare.like_for_like(
      'python -m launch.run --config=configs/tier.py:ladder '
      '--config.ppo.architecture=mynet:DeepSets --config.methods=ppo '
      '--workdir=w', 'w', ['ppo@mynet:DeepSets'], 2)
  # The network is kept, and the MLP's PPO is named so that it stays the
  # MLP's under it: not a comparison of the network with itself.
  assert ('--config.ppo.architecture=mynet:DeepSets '
          '--config.methods=ppo@mynet:DeepSets,ppo@mlp ') in hint
  config = tier_config.get_config('ladder')
  config.ppo.architecture = 'mynet:DeepSets'
  config.methods = 'ppo@mynet:DeepSets,ppo@mlp'
  got = [m.name for m in experiment_lib.build(config).methods]
  assert got == ['ppo@mynet:DeepSets', 'ppo']
  hint = compare.like_for_like(
      'python -m launch.run --config=x.py --config.methods=apgt_a0.5@smp '
      '--workdir=w', 'w', ['apgt_a0.5@smp'], 20)
  assert '--config.methods=apgt_a0.5@smp,ppo_smp,ppo ' in hint


def test_claims_judge_the_transfer_claim_on_smp_against_ppo_smp():
  from launch.scoring import claims  # pylint: disable=import-outside-toplevel
  from tests.test_claims import _results  # pylint: disable=import-outside-toplevel
  # The MLP rows: apgt level with PPO. On smp: apgt_a0.25@smp 0.2 ahead of
  # ppo_smp, apgt_a0.5@smp 0.2 behind it; ppo_smp itself far above MLP PPO,
  # so a claim judged against MLP PPO would read both as ahead.
  results = _results(lambda m, t: [0.5] * 5)
  runs = {'ppo_smp': 0.7, 'apgt_a0.25@smp': 0.9, 'apgt_a0.5@smp': 0.5}
  for row in [r for r in results if r['method'] == 'ppo']:
    for method, value in runs.items():
      results.append(dict(row, method=method, phases={
          'success_per_run': [[value] * 5] * 5}))
  rows = [r for r in claims.judge(results) if r['method'].endswith('@smp')]
  got = {(r['table'], r['phase'], r['method']): (r['reference'],
                                                 r['difference'])
         for r in rows}
  assert got[('III', 'end', 'apgt_a0.25@smp')] == ('ppo_smp',
                                                   pytest.approx(0.2))
  assert got[('IV', '40%', 'apgt_a0.5@smp')] == ('ppo_smp',
                                                 pytest.approx(-0.2))
  assert len(rows) == 2 * 2 * 2  # Two methods, two tables, two phases.
  assert all(r['claim'].startswith('on smp') for r in rows)
  # Without the smp rows (the GAE protocol's references have none), the
  # text says the claim is not judged, and how to make them.
  text, _ = claims.claims_of([
      os.path.join(baselines.SCORES_DIR, f'{name}.json')
      for name in ('reacher3', 'reacher4')])
  assert ('"on smp: alpha 0.25 and 0.5 beat PPO on smp" is not judged: no '
          'apgt_a0.25@smp, apgt_a0.5@smp runs (python -m launch.run '
          '--config=configs/tier.py:paper,gae --config.methods='
          'apgt_a0.25@smp,apgt_a0.5@smp).') in text
  # With them (the paper protocol's references), it is judged.
  text, _ = claims.claims_of(['ref:paper_protocol/reacher3',
                              'ref:paper_protocol/reacher4'])
  assert 'is not judged: no apgt_a0.25@smp' not in text
  assert '| on smp: alpha 0.25 and 0.5 beat PPO on smp | III | 40% |' in text


def test_the_cost_figure_names_close_front_rows_in_other_places():
  # Two front rows 0.02 in success and 1.02x apart: both named, the second
  # where its name clears the first's (above right and below right would
  # touch it: a line is 8 points, 0.027 in success); a third row off the
  # front that close to a named one is left unnamed (leaderboard.md has
  # it); a far one above right.
  points = [(1.0, 0.30), (1.02, 0.32), (1.03, 0.31), (5.0, 0.9)]
  front = board_lib.pareto_front(points)
  assert front == [0, 1, 3]
  named = board_plots._labelled(points, front)
  assert set(named) == {0, 1, 3}
  assert named[0] == named[3] == ((4, 3), 'left')
  assert named[1] == ((4, 13), 'left')


def test_the_cost_figure_moves_no_name_onto_another():
  # The ladder's floor: three front rows 0.04 apart in success, each named
  # above right; the middle one's name, moved below right, would have
  # printed over the first's (its bug: "somodular_zeroshot_smp").
  points = [(0.66, 0.02), (0.71, 0.06), (0.80, 0.02)]
  names = ['source_policy', 'modular_zeroshot_smp',
           'modular_zeroshot_transformer']
  front = board_lib.pareto_front(points)
  named = board_plots._labelled(points, front, names)
  assert set(front) <= set(named)
  assert named[0] == named[1] == ((4, 3), 'left')
  # And a name far off in cost does not block one at the same height.
  named = board_plots._labelled([(1.0, 0.5), (8.0, 0.5)], [0], ['ppo', 'x'])
  assert named == {0: ((4, 3), 'left'), 1: ((4, 3), 'left')}

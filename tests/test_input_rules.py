"""The source-input rules study: the choice and its table, on hand-made
results with known answers, and a clear error for a mismatched study."""

import json
import os

import pytest

from launch.scoring import claims
from launch import input_rules as input_rules_cmd
from launch.scoring import input_rules
from launch.scoring import inputs as inputs_lib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_choose_counts_targets_above_half_first():
  shares = {'clip': {'a': 0.9, 'b': 0.6, 'c': 0.1},    # 2 above, mean 0.53
            'mean': {'a': 0.51, 'b': 0.1, 'c': 0.1},   # 1 above, mean 0.24
            'centre': {'a': 0.4, 'b': 1.0, 'c': 1.0}}  # 2 above, mean 0.8
  rule, score = input_rules.choose(shares)
  assert rule == 'centre'
  assert score['clip'] == (2, pytest.approx(1.6 / 3))
  assert score['mean'] == (1, pytest.approx(0.71 / 3))


def test_choose_breaks_a_full_tie_towards_clip():
  shares = {'mean': {'a': 0.7}, 'centre': {'a': 0.7}, 'clip': {'a': 0.7}}
  assert input_rules.choose(shares)[0] == 'clip'
  # 0.5 itself is not above 0.5.
  assert input_rules.choose({'mean': {'a': 0.5}, 'centre': {'a': 0.6}}
                            )[0] == 'centre'


def test_choose_refuses_bad_input():
  with pytest.raises(ValueError, match='No rules'):
    input_rules.choose({})
  with pytest.raises(ValueError, match=r"Unknown rules \['nope'\]; valid: "
                     'clip, mean, centre'):
    input_rules.choose({'nope': {'a': 1.0}})
  with pytest.raises(ValueError, match='same targets'):
    input_rules.choose({'clip': {'a': 1.0}, 'mean': {'b': 1.0}})


def _results(gain, g1_share):
  """apgt_a0.5 and PPO on the eight targets, 4 runs: PPO 0.5 in every
  phase, apgt 0.5 + gain; G1's share g1_share in every phase."""
  out = []
  for targets in claims.TABLES.values():
    for target in targets:
      for method, value in (('ppo', 0.5), ('apgt_a0.5', 0.5 + gain)):
        out.append({
            'target': target, 'method': method, 'episodes': 1000,
            'num_seeds': 4,
            'phases': {'success_per_run': [[value] * 5] * 4},
            'final_success': {'per_run': [value] * 4},
            'selection': None if method == 'ppo' else {
                'reacher2/G1': [g1_share] * 5,
                'reacher2/G2': [1 - g1_share] * 5}})
  return out


def test_study_reports_selection_and_gains_per_rule():
  data = input_rules.study_of({'clip': _results(0.25, 0.9),
                               'mean': _results(0.0, 0.2)})
  assert data['chosen'] == 'clip'
  clip = data['rules']['clip']['apgt_a0.5']
  assert clip['targets']['insert4/g']['share'] == pytest.approx(0.9)
  # Identical paired runs: every resample gives the same 0.25.
  assert clip['targets']['insert4/g']['gains']['40%'] == pytest.approx(
      (0.25, 0.25, 0.25))
  assert clip['tables']['III']['end'] == pytest.approx((0.25, 0.25, 0.25))
  assert data['score']['mean'] == {'targets_above_half': 0,
                                   'mean_share': pytest.approx(0.2)}
  text = input_rules_cmd.markdown(data)
  assert 'Chosen rule: **clip**' in text
  assert '| insert4/g | 0.90 · +0.25 [+0.25, +0.25]' in text
  # A table's share is its four targets' mean (0.9 each: 0.90).
  assert ('| Table IV | 0.90 · +0.25 [+0.25, +0.25] · +0.25 [+0.25, +0.25] | '
          '0.20 · +0.00 [+0.00, +0.00]') in text  # clip's column first.
  json.dumps(data)  # The study is written as json.


def test_a_study_of_other_episodes_than_the_reference_is_refused(tmp_path):
  with pytest.raises(ValueError, match='holds none of the rule folders'):
    input_rules.gather(str(tmp_path))
  os.makedirs(tmp_path / 'clip' / 'reacher3')
  with pytest.raises(ValueError, match='not a workdir'):
    input_rules.gather(str(tmp_path))
  ppo = {'target': 'reacher3/g', 'method': 'ppo', 'episodes': 40,
         'time_limit': 2.0, 'protocol': 'paper'}
  with pytest.raises(ValueError, match='ran 40 episodes of 2.0 s under '
                     'paper, the PPO reference .* 1000 of 2.0 s'):
    input_rules._ppo_reference('reacher3', 'paper', [ppo])  # pylint: disable=protected-access


def test_gains_refuse_runs_whose_seeds_differ():
  results = _results(0.25, 0.9)
  for r in results:
    if r['method'] == 'apgt_a0.5' and r['target'] == 'reacher4/g':
      r['job_seeds'] = [[4, 5, 6, 7]]
  with pytest.raises(ValueError, match=r'apgt_a0.5 against ppo: .* on '
                     r'reacher4/g the seeds are \[4, 5, 6, 7\] and '
                     r'\[0, 1, 2, 3\]'):
    input_rules.study_of({'clip': results})


# A study entry as the committed study's report.json holds one: 20 runs of
# seeds 0-19 (recorded before job_seeds were), 1000 episodes of 2 s under
# the paper protocol, and its launch.run command.
_COMMAND = ('MUJOCO_GL=egl python -m launch.run --config=configs/reacher3.py '
            '--config.methods=apgt_a0.25,apgt_a0.5 '
            '--config.apgt.source_constants=clip '
            '--workdir=workdir/rules/clip/reacher3')


def _study_entry(**changes):
  entry = {'target': 'reacher3/g', 'method': 'apgt_a0.5', 'episodes': 1000,
           'time_limit': 2.0, 'protocol': 'paper', 'num_seeds': 20,
           'commands': [_COMMAND]}
  return dict(entry, **changes)


def test_the_ppo_reference_matching_the_study_is_taken():
  ppo = input_rules._ppo_reference('reacher3', 'paper', [_study_entry()])  # pylint: disable=protected-access
  assert {p['target'] for p in ppo} == {'reacher3/g', 'reacher3/g_prime'}
  assert {p['method'] for p in ppo} == {'ppo'}


@pytest.mark.parametrize('changes, message', [
    ({'job_seeds': [list(range(20, 40))]},
     r"reacher3/g: the workdir's apgt_a0.5 ran seeds 20-39, the PPO "
     r'reference .*reacher3.json seeds 0-19; the gains pair run k of both.'),
    ({'num_seeds': 10},
     r"ran seeds 0-9, the PPO reference .* seeds 0-19"),
    ({'job_seeds': [[0, 2, 4]]}, r'ran seeds \[0, 2, 4\]'),
    ({'commands': [_COMMAND + ' --config.ppo.num_envs=4']},
     r"reacher3/g: the workdir's PPO config differs from the PPO reference "
     r".*reacher3.json's in num_envs \(4 vs 8\)\.$"),
    ({'commands': [_COMMAND + ' --config.ppo.learning_rate=3e-4 '
                   '--config.ppo.norm_obs=False']},
     r'in learning_rate \(0.0003 vs 0.001\), norm_obs \(False vs True\)'),
])
def test_a_study_unlike_the_ppo_reference_is_refused(changes, message):
  with pytest.raises(ValueError, match=message):
    input_rules._ppo_reference('reacher3', 'paper', [_study_entry(**changes)])  # pylint: disable=protected-access


def test_a_workdirs_recorded_ppo_config_is_checked():
  reference = input_rules.command_ppo_config(_COMMAND, 'paper')
  # A workdir's config.json holds the whole config, as it ran; a field
  # added to PPOConfig since (one side only) is not a difference.
  recorded = {k: v for k, v in reference.items() if k != 'policy_head'}
  assert input_rules._ppo_reference('reacher3', 'paper', [_study_entry()],  # pylint: disable=protected-access
                                    recorded)
  with pytest.raises(ValueError, match=r'in hidden \(32 vs 64\), num_envs '
                     r'\(2 vs 8\)\.'):
    input_rules._ppo_reference('reacher3', 'paper', [_study_entry()],  # pylint: disable=protected-access
                               dict(recorded, num_envs=2, hidden=32))


def test_command_ppo_config_reads_protocol_and_overrides():
  config = input_rules.command_ppo_config(_COMMAND, 'paper')
  assert (config['gae_lambda'], config['num_envs']) == (0.0, 8)
  assert input_rules.command_ppo_config(_COMMAND, 'gae')['gae_lambda'] == 0.95
  # The file's protocol suffix wins over the recorded name (custom).
  assert input_rules.command_ppo_config(
      _COMMAND.replace('reacher3.py', 'reacher3.py:authors'),
      'custom')['num_envs'] == 1
  spaced = input_rules.command_ppo_config(
      'python -m launch.run --config configs/insert4.py '
      '--config.ppo.num_envs 2 --config.ppo.norm_adv=false', 'paper')
  assert (spaced['num_envs'], spaced['norm_adv']) == (2, False)
  with pytest.raises(ValueError, match="Cannot read 'maybe' as a bool"):
    input_rules.command_ppo_config(_COMMAND + ' --config.ppo.norm_adv=maybe',
                                   'paper')


def test_the_committed_study_passes_its_checks_and_gives_its_json():
  # The shipped PPO references carry the study's seeds, episodes, time
  # limit, protocol and (rebuilt from their commands) PPO config.
  study = os.path.join(ROOT, 'baselines', 'input_rules')
  data = json.loads(json.dumps(input_rules.study(study)))
  with open(os.path.join(study, 'input_rules.json')) as f:
    assert data == json.load(f)
  # The config check ran: every entry on both sides records its command.
  for rule in ('clip', 'mean', 'centre'):
    for name in os.listdir(os.path.join(study, rule)):
      _, own, _, _ = inputs_lib.load_input(os.path.join(study, rule, name))
      assert all(r['commands'] for r in own)
      _, ref, _, _ = inputs_lib.load_input(inputs_lib.reference_path(
          name[:-len('.json')], own[0]['protocol']))
      assert all(r['commands'] for r in ref if r['method'] == 'ppo')

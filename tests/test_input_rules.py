"""The source-input rules study: the choice and its table, on hand-made
results with known answers, and a clear error for a mismatched study."""

import json
import os

import pytest

from launch import claims
from launch import input_rules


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
  text = input_rules.markdown(data)
  assert 'Chosen rule: **clip**' in text
  assert '| insert4/g | 0.90 · +0.25 [+0.25, +0.25]' in text
  assert ('| Table IV | · +0.25 [+0.25, +0.25] · +0.25 [+0.25, +0.25] | '
          '· +0.00 [+0.00, +0.00]') in text  # clip's column first.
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

"""The transfer ladder's config: its targets, sources and agents build."""

import json
import os

import pytest

import baselines
from configs import ladder
from launch.sweep import experiment
from launch.sweep import methods as methods_lib
from launch.sweep import workdir as workdir_lib


@pytest.mark.parametrize('protocol', ['paper', 'gae'])
def test_ladder_builds_every_agent_with_shipped_sources(protocol):
  config = ladder.get_config(protocol)
  exp = experiment.build(config)
  assert exp.targets == ('insert5/g', 'insert5/g_prime', 'insert6/g',
                         'insert6/g_prime')
  assert config.episodes == 600 and config.time_limit == 2.0
  for source in exp.sources:
    assert os.path.exists(exp.source_path(source))
  # Every target has a source on its own goal: the selection's right answer.
  for target in exp.targets:
    goal = target.split('/')[1]
    assert any(s.endswith('/' + goal) for s in exp.sources
               if s.startswith('insert'))
  # APGT and PTF take sources of different arms (two to four motors).
  experiment.check_agents(exp, workdir_lib.plain(config))


def test_ladder_sources_are_recorded():
  for directory in (baselines.SOURCES_DIR,
                    baselines.shipped_sources_dir('paper')):
    with open(os.path.join(directory, 'sources.json')) as f:
      tasks = {r['task']: r for r in json.load(f)['sources']}
    for task in ('insert3/g', 'insert3/g_prime', 'insert4/g',
                 'insert4/g_prime'):
      assert tasks[task]['eval_success'] >= 0.8


# The reference scores of the default protocol hold the paper's six methods
# and the five baselines; GAE's the paper's six.
ALL_METHODS = ('ppo', 'apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75', 'apgt_a1',
               'ptf', 'finetune', 'kickstart', 'source_policy', 'distill',
               'shaping')
# Both tiers' references also hold all six of the modular family.
TIER_METHODS = ALL_METHODS + ('ppo_smp', 'ppo_transformer',
                              'modular_zeroshot_smp',
                              'modular_zeroshot_transformer',
                              'modular_finetune_smp',
                              'modular_finetune_transformer',
                              # The control networks (PPO on the MLP with the
                              # modular nets' normaliser, their std, or both).
                              'ppo@mlp_featnorm', 'ppo@mlp_sharedstd',
                              'ppo@mlp_featnorm_sharedstd',
                              # Transfer on the SMP network (issue 34).
                              'apgt_a0.25@smp', 'apgt_a0.5@smp',
                              'shaping@smp', 'kickstart@smp',
                              # The distilled critic under a fresh actor.
                              'modular_critic_smp')
# Rows of one tier alone: issue 34 asked for PTF on SMP and the transfer
# rows on the transformer on the ladder only.
PAPER_ONLY = ()
LADDER_ONLY = ('apgt_a0.25@transformer', 'shaping@transformer', 'ptf@smp')


def _default_set_sha256():
  from agents.sources import file_sha256  # pylint: disable=import-outside-toplevel
  directory = baselines.default_sources_dir('paper')
  return {t: file_sha256(baselines.source_path(t, directory))
          for t in (*baselines.SOURCE_TASKS, 'insert3/g', 'insert3/g_prime',
                    'insert4/g', 'insert4/g_prime')}


def _check_sources(results):
  """Every transfer entry names the hashes of the default set's models it
  read; PPO reads none."""
  shipped = _default_set_sha256()
  for r in results:
    if methods_lib.parse(r['method']).agent == 'ppo':  # PPO on any network.
      assert r['source_sha256'] == {}
    else:
      assert r['source_sha256'] and all(
          shipped[k] == v for k, v in r['source_sha256'].items()), r['method']


def test_ladder_reference_scores_hold_the_hard_property():
  with open(os.path.join(baselines.SCORES_DIR, 'ladder.json')) as f:
    report = json.load(f)
  rows = {(r['target'], r['method']): r for r in report['results']}
  targets = ladder.get_config().targets.split(',')
  for target in targets:
    for method in TIER_METHODS + LADDER_ONLY:
      row = rows[(target, method)]
      assert row['num_seeds'] == 20 and row['episodes'] == 600
      assert row['protocol'] == 'paper' and row['commits']
    # Hard: PPO alone ends at most half-way at the ladder's budget.
    assert rows[(target, 'ppo')]['final_success']['iqm'] <= 0.5
  assert len(rows) == 4 * len(TIER_METHODS + LADDER_ONLY)
  _check_sources(report['results'])


def test_reference_scores_of_both_protocols_are_complete():
  for sub, protocol, methods in (('', 'gae', ALL_METHODS[:6]),
                                 ('paper_protocol', 'paper',
                                  TIER_METHODS + PAPER_ONLY)):
    for name in ('reacher3', 'reacher4', 'insert3', 'insert4'):
      with open(os.path.join(baselines.SCORES_DIR, sub,
                             name + '.json')) as f:
        results = json.load(f)['results']
      assert sorted(r['method'] for r in results) == sorted(methods * 2)
      assert {r['protocol'] for r in results} == {protocol}
      assert {r['num_seeds'] for r in results} == {20}
      _check_sources(results)


# The shipped modular rows made before a job recorded the pretrained file it
# read (`launch.sweep.jobs`): they are named here, so that a new row
# without its hash fails below rather than passing unseen.
NO_PRETRAINED_HASH = {
    ('ladder.json', 'modular_finetune_smp'),
    ('ladder.json', 'modular_finetune_transformer'),
    ('ladder.json', 'modular_zeroshot_smp'),
    ('ladder.json', 'modular_zeroshot_transformer'),
} | {(f'paper_protocol/{n}.json', m)
     for n in ('reacher3', 'reacher4', 'insert3', 'insert4')
     for m in ('modular_finetune_smp', 'modular_zeroshot_smp',
               'modular_zeroshot_transformer')}


def test_every_modular_row_names_the_shipped_pretrained_network():
  """Each shipped row of a method that starts from a pretrained network
  records its file's SHA-256 (`pretrained_sha256`), and that is the hash
  `baselines/modular/models.json` gives the file of its tier and network
  (paper_smp.pt for a paper-tier SMP row)."""
  with open(os.path.join(os.path.dirname(baselines.SCORES_DIR), 'modular',
                         'models.json')) as f:
    index = json.load(f)
  missing, checked = set(), 0
  for sub, names in (('', ['ladder']), ('paper_protocol', [
      'reacher3', 'reacher4', 'insert3', 'insert4'])):
    for name in names:
      rel = os.path.join(sub, name + '.json') if sub else name + '.json'
      with open(os.path.join(baselines.SCORES_DIR, rel)) as f:
        results = json.load(f)['results']
      for r in results:
        if not r['method'].startswith('modular_'):
          continue
        hashes = r.get('pretrained_sha256')
        if hashes is None:
          missing.add((rel, r['method']))
          continue
        network = r['method'].rsplit('_', 1)[1]
        tier = 'ladder' if name == 'ladder' else 'paper'
        assert set(hashes) == {f'{tier}_{network}.pt'}, (rel, r['method'])
        for file, sha in hashes.items():
          assert sha == index[file]['sha256'], (rel, r['method'], file)
          checked += 1
  assert missing == NO_PRETRAINED_HASH
  assert checked == 4 + 8 * 2  # modular_critic_smp; finetune_transformer.

"""The transfer ladder's config: its targets, sources and agents build."""

import json
import os

import pytest

import baselines
from configs import ladder
from launch import experiment
from launch import sweep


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
  experiment.check_agents(exp, sweep._plain(config))  # pylint: disable=protected-access


def test_ladder_sources_are_recorded():
  for directory in (baselines.SOURCES_DIR,
                    baselines.shipped_sources_dir('paper')):
    with open(os.path.join(directory, 'sources.json')) as f:
      tasks = {r['task']: r for r in json.load(f)['sources']}
    for task in ('insert3/g', 'insert3/g_prime', 'insert4/g',
                 'insert4/g_prime'):
      assert tasks[task]['eval_success'] >= 0.8

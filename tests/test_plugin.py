"""The README's "Plug in your own agent" example, run as written."""

import re
import sys

import numpy as np

import agents
import hetero_suite
from agents import loop

README = __file__.rsplit('/tests/', 1)[0] + '/README.md'


def _example_module():
  text = open(README).read()
  section = text.split('### Plug in your own agent', 1)[1]
  return re.findall(r'```python\n(.*?)```', section, re.S)[0]


def test_readme_agent_runs_through_the_loop(tmp_path, monkeypatch):
  (tmp_path / 'my_agent.py').write_text(_example_module())
  monkeypatch.syspath_prepend(str(tmp_path))
  seeds = [0, 1]
  venv = hetero_suite.VectorEnv.for_seeds('reacher2', 'g', seeds, 2)
  info = agents.TaskInfo('reacher2/g', venv.state_spec.names,
                         venv.action_spec.names)
  agent = agents.make('my_agent:RandomAgent', info, seeds)
  log = loop.train(agent, venv, num_seeds=2, episodes=3)
  assert log.returns.shape == (2, 3) and np.isfinite(log.returns).all()
  agent.save(str(tmp_path / 'ckpt.json'))
  agent.restore(str(tmp_path / 'ckpt.json'))
  sys.modules.pop('my_agent', None)

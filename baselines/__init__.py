"""Pretrained source models and reference scores of hetero-suite.

- `sources/`: PPO source models of the paper's study (reacher2 G1-G4),
  made by `python -m launch.run --config=configs/sources.py`, with their
  measured success in `sources/sources.json`; `sources/paper/`: the same,
  trained under the paper protocol (`configs/sources.py:paper`).
- `paper_tables.json`: the paper's Tables III and IV.
- `calibration/`: the paper protocol's PPO calibration search.
- `diagnostics/`: reports of the oracle and null source diagnostics.
- `scores/`: reference `report.json`s of the paper's experiments, to put a
  new agent's report beside (`python -m launch.report WORKDIR
  baselines/scores/insert4.json`).
"""

import os

SOURCES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                           'sources')
SCORES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                          'scores')
# The paper's Tables III and IV, as data.
PAPER_TABLES = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                            'paper_tables.json')
# The paper's source tasks (Sec. IV-B).
SOURCE_TASKS = ('reacher2/G1', 'reacher2/G2', 'reacher2/G3', 'reacher2/G4')


def shipped_sources_dir(protocol='gae'):
  """The shipped source models of a protocol: `sources/` (GAE) or
  `sources/<protocol>/` (e.g. the paper protocol's, trained under it)."""
  if protocol in (None, 'gae', 'custom'):
    return SOURCES_DIR
  return os.path.join(SOURCES_DIR, protocol)


def source_path(task_id, directory=None, protocol='gae'):
  """Where the source model of `task_id` lives, e.g. reacher2_G1.pt.

  `directory` None or empty: the shipped models of `protocol`.
  """
  return os.path.join(directory or shipped_sources_dir(protocol),
                      task_id.replace('/', '_') + '.pt')

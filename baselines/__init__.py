"""Pretrained source models and reference scores of hetero-suite.

- `sources/`: PPO source models of the paper's study (reacher2 G1-G4),
  made by `python -m launch.run --config=configs/sources.py`, with their
  measured success in `sources/sources.json`.
- `scores/`: reference `report.json`s of the paper's experiments, to put a
  new agent's report beside (`python -m launch.report WORKDIR
  baselines/scores/insert4.json`).
"""

import os

SOURCES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                           'sources')
SCORES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                          'scores')
# The paper's source tasks (Sec. IV-B).
SOURCE_TASKS = ('reacher2/G1', 'reacher2/G2', 'reacher2/G3', 'reacher2/G4')


def source_path(task_id, directory=None):
  """Where the source model of `task_id` lives, e.g. reacher2_G1.pt.

  `directory` None or empty: the shipped models, `SOURCES_DIR`.
  """
  return os.path.join(directory or SOURCES_DIR,
                      task_id.replace('/', '_') + '.pt')

"""Pretrained source models and reference scores of hetero-suite.

- `sources/`: PPO source models, trained under the GAE protocol by
  `python -m launch.run --config=configs/sources.py:gae`: the paper's
  reacher2 G1-G4 and the transfer ladder's insert3 and insert4 on g and g',
  with their measured success and critic quality in `sources/sources.json`;
  the set every protocol transfers from by default (`default_sources_dir`,
  by the criterion of configs/base.py). `sources/paper/`: the same, trained
  under the paper protocol (`configs/sources.py`), selectable with
  `--config.sources_dir`.
- `modular/`: modular networks (SMP, transformer) pretrained by
  distillation of each tier's source models (`python -m launch.pretrain`),
  with `modular/models.json` (hashes, sources, budget, success on the
  sources' tasks); the modular methods' starting points.
- `paper_tables.json`: the paper's Tables III and IV.
- `calibration/`: the PPO calibration searches of the paper and authors
  protocols; `input_rules/`: the study that decided the source-input rule
  (`python -m launch.input_rules baselines/input_rules`); `ladder/`: the
  search behind the transfer ladder's targets and budget.
- `scores/`: reference `report.json`s under the current defaults: the
  paper protocol's in `scores/paper_protocol/` and `scores/ladder.json`,
  GAE's in `scores/<experiment>.json` and `scores/ladder_gae.json`, to put
  a new agent's report beside (`python -m launch.report WORKDIR
  ref:insert4`); `claims/` and `leaderboard/`: what they say.
- `diagnostics/`: reports of the diagnostics of the paper's claims (oracle,
  null and wall-aware sources, input rules, PTF's settings), and the
  superseded reference scores, each folder with what produced them
  (`*/superseded_*/`, `*/clip_reference/`).
"""

import functools
import json
import os

SOURCES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                           'sources')
SCORES_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                          'scores')
# The paper's Tables III and IV, as data.
PAPER_TABLES = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                            'paper_tables.json')


@functools.lru_cache(maxsize=1)
def paper_tables():
  """The paper's Tables III and IV: {name: {'title', 'targets',
  'experiments', 'rows': {method: {'reward'|'success': [5]}}}}, the one
  place that says which targets and experiments each table averages."""
  with open(PAPER_TABLES) as f:
    return json.load(f)['tables']


# The paper's source tasks (Sec. IV-B).
SOURCE_TASKS = ('reacher2/G1', 'reacher2/G2', 'reacher2/G3', 'reacher2/G4')


def shipped_sources_dir(protocol='gae'):
  """The shipped source models trained under a protocol: `sources/` (GAE)
  or `sources/<protocol>/` (the paper protocol's, trained under it)."""
  if protocol in (None, 'gae', 'custom'):
    return SOURCES_DIR
  if protocol == 'authors':  # No models of its own: the paper protocol's.
    protocol = 'paper'
  return os.path.join(SOURCES_DIR, protocol)


# The set each protocol transfers from by default, by the criterion written
# in configs/base.py (the highest mean explained variance of the sources'
# own critics among the sets whose every source succeeds at least 0.8):
# the GAE-trained set for every protocol.
DEFAULT_SOURCES_TRAINED_UNDER = {'gae': 'gae', 'paper': 'gae',
                                 'authors': 'gae', 'custom': 'gae'}


def default_sources_dir(protocol='gae'):
  """The source models a protocol transfers from when `sources_dir` is
  empty (`DEFAULT_SOURCES_TRAINED_UNDER`)."""
  return shipped_sources_dir(
      DEFAULT_SOURCES_TRAINED_UNDER.get(protocol or 'gae', protocol))


def source_path(task_id, directory=None, protocol='gae'):
  """Where the source model of `task_id` lives, e.g. reacher2_G1.pt.

  `directory` None or empty: the models `protocol` transfers from by
  default (`default_sources_dir`).
  """
  return os.path.join(directory or default_sources_dir(protocol),
                      task_id.replace('/', '_') + '.pt')

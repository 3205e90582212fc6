"""Trains the source models: the paper's reacher2 G1-G4 and the ladder's inserts.

    python -m launch.run --config=configs/sources.py

exports the best run of each task to workdir/sources/sources/. The shipped
models in baselines/sources/ are replaced only when asked for explicitly:

    python -m launch.run --config=configs/sources.py \
        --config.export_sources_to=baselines/sources --overwrite
"""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'sources'
  # The sources are this sweep's targets: the paper's (Sec. IV-B), then the
  # transfer ladder's insert3 and insert4 on g and g' (configs/ladder.py).
  config.targets = base.SOURCES + ',' + base.LADDER_SOURCES
  config.sources = ''
  config.methods = 'ppo'
  config.num_seeds = 4  # The best of 4 runs becomes the source model.
  config.episodes = 1500
  config.export_sources = True
  return config

"""Trains the reacher2 G1-G4 source models.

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
  config.targets = base.SOURCES  # The sources are this sweep's targets.
  config.sources = ''
  config.methods = 'ppo'
  config.num_seeds = 4  # The best of 4 runs becomes the source model.
  config.episodes = 1500
  config.export_sources = True
  return config

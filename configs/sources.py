"""Trains the reacher2 G1-G4 source models into baselines/sources/.

    python -m launch.run --config=configs/sources.py
"""

from configs import base


def get_config():
  config = base.get_config()
  config.name = 'sources'
  config.targets = base.SOURCES  # The sources are this sweep's targets.
  config.sources = ''
  config.methods = 'ppo'
  config.num_seeds = 4  # The best of 4 runs becomes the source model.
  config.episodes = 1500
  config.export_sources_to = 'baselines/sources'
  return config

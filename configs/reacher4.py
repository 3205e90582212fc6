"""Sec. IV-B: 4-link reacher targets g and g', reacher2 G1-G4 as sources."""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'reacher4'
  config.targets = 'reacher4/g,reacher4/g_prime'
  return config

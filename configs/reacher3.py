"""Sec. IV-B: 3-link reacher targets g and g', reacher2 G1-G4 as sources."""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'reacher3'
  config.targets = 'reacher3/g,reacher3/g_prime'
  return config

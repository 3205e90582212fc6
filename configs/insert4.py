"""Sec. IV-C: 4-link insert targets g and g', reacher2 G1-G4 as sources."""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'insert4'
  config.targets = 'insert4/g,insert4/g_prime'
  return config

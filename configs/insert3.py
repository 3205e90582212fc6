"""Sec. IV-C: 3-link insert targets g and g', reacher2 G1-G4 as sources."""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'insert3'
  config.targets = 'insert3/g,insert3/g_prime'
  return config

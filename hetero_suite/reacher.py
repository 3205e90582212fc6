"""Reacher domain: an N-link planar arm reaches a goal near its maximal reach."""

from dm_control.utils import containers

from hetero_suite import arm

SUITE = containers.TaggedTasks()


def get_model_and_assets(n_links):
  """Returns a tuple containing the model XML string and a dict of assets."""
  return arm.get_model_and_assets(n_links)


def make(goal_name, n_links, time_limit, random, environment_kwargs,
         include_velocity=False):
  """Builds the `n_links` reacher with goal `goal_name` (see `SUITE`)."""
  physics = arm.build_physics(Physics, get_model_and_assets, n_links)
  task = Reacher(goal_name, include_velocity=include_velocity, random=random)
  return arm.make_environment(physics, task, time_limit, environment_kwargs)


# G1, G2, G3, G4, g, g_prime and random, one factory each.
arm.add_goal_tasks(SUITE, make, 'reacher')


class Physics(arm.Physics):
  """Physics of the N-link reacher."""


class Reacher(arm.ArmTask):
  """Reach the goal with the fingertip; nothing stands in the way."""

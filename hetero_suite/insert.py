"""Insert domain: the N-link arm must pass through a narrow slot in a wall."""

import math

from dm_control.utils import containers
import numpy as np

from hetero_suite import arm
from hetero_suite import goals

SUITE = containers.TaggedTasks()

# The wall stands across the goal's ray, between the base and the goal, with
# the slot centred on the ray. It is 2 cm thick, its faces 0.14 m and 0.16 m
# from the base, so the arm reaches the goal (0.17-0.21 m out, inside the
# goal radius) only with its last links through the slot. The slot leaves
# 1 cm of play on each side of a link (2 cm thick); the wall reaches 0.16 m to
# each side, so that its ends lie beyond the reach (0.2 m) and the arm cannot
# go round it. 2 cm, not 1: the fingertip moves up to 2.8 cm per 100 Hz
# physics step under bang-bang control, and a link must not jump through the
# wall between two steps (link and wall together are 4 cm thick). Prior art
# (hierarchical_morphology_transfer's reacher_insert) uses a 0.054 m slot
# 0.18 m from the base of a 0.2 m arm; ours is deeper and narrower so that
# the task is clearly harder than the reacher.
WALL_DISTANCE = 0.15
WALL_THICKNESS = 0.02
SLOT_WIDTH = 0.04
WALL_HALF_LENGTH = 0.16

# Rejection sampling of a wall-free initial arm; even the 1-link arm, whose
# free set is the smallest, is accepted in over half of the draws.
_MAX_INIT_ATTEMPTS = 1000


def get_model_and_assets(n_links):
  """Returns a tuple containing the model XML string and a dict of assets."""
  return arm.get_model_and_assets(
      n_links, wall=(WALL_DISTANCE, SLOT_WIDTH, WALL_HALF_LENGTH,
                     WALL_THICKNESS))


def make(goal_name, n_links, time_limit, random, environment_kwargs,
         include_velocity=False):
  """Builds the `n_links` insert task with goal `goal_name` (see `SUITE`)."""
  physics = arm.build_physics(Physics, get_model_and_assets, n_links)
  task = Insert(goal_name, include_velocity=include_velocity, random=random)
  return arm.make_environment(physics, task, time_limit, environment_kwargs)


# G1, G2, G3, G4, g, g_prime and random, one factory each.
arm.add_goal_tasks(SUITE, make, 'insert')


class Physics(arm.Physics):
  """Physics of the N-link arm and the wall."""

  def set_wall_angle(self, angle: float) -> None:
    """Turns the wall about the base so that its slot faces `angle`."""
    self.named.model.body_quat['wall'] = wall_quat(angle)


def wall_quat(angle):
  """Quaternion (w, x, y, z) of a rotation by `angle` about the z axis."""
  return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


class Insert(arm.ArmTask):
  """Reach the goal behind the wall by passing through its slot."""

  def random_goal_distance_range(self):
    # The wall stands at a fixed distance in front of the goal, so random
    # goals vary in angle only.
    return (goals.GOAL_DISTANCE, goals.GOAL_DISTANCE)

  def place_goal(self, physics, goal):
    super().place_goal(physics, goal)
    physics.set_wall_angle(goal.angle)

  def randomize_arm(self, physics):
    """Samples joint angles until the arm does not touch the wall."""
    for _ in range(_MAX_INIT_ATTEMPTS):
      super().randomize_arm(physics)
      physics.forward()
      if physics.arm_wall_contacts() == 0:
        return
    raise RuntimeError(f'No wall-free initial arm in {_MAX_INIT_ATTEMPTS} '
                       'draws; the wall geometry leaves no room.')

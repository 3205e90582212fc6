"""Goal positions shared by every arm, and the task names that denote them.

The paper (Sec. IV-B, Fig. 6) uses four source goals G1-G4 for the 2-link
reacher, a target goal g equal to G1 and a target goal g' that lies between G1
and G4. Because every arm in this suite has the same total reach (see
`arm.REACH`), one set of goal positions serves every number of links and both
domains: `load('insert4', 'g')` has the goal of `load('reacher2', 'G1')`.
"""

import dataclasses
import math

import numpy as np

# Distance of every fixed goal from the arm's base. Near maximal reach, as the
# paper sets its goals ("the farthest position that the robot arms are able to
# reach", Sec. IV-A), but inside the goal radius of a straight arm so that the
# 1-link arm can solve the reacher task too.
GOAL_DISTANCE = 0.19

# Random goals (task `random`) of the reacher are drawn at a distance in this
# range; the insert domain always uses `GOAL_DISTANCE`, because its wall sits
# at a fixed distance in front of the goal.
RANDOM_GOAL_DISTANCE = (0.05, GOAL_DISTANCE)


@dataclasses.dataclass(frozen=True)
class Goal:
  """A goal position in the arm's plane, given in polar form.

  Attributes:
    name: the task name that selects this goal.
    angle: angle of the goal around the base, radians, counter-clockwise from
      the x axis.
    distance: distance of the goal from the base, metres.
  """

  name: str
  angle: float
  distance: float = GOAL_DISTANCE

  def __post_init__(self):
    if not 0 < self.distance:
      raise ValueError(f'Goal distance must be positive, got {self.distance}.')

  @property
  def xy(self) -> np.ndarray:
    """The goal's position (x, y) in metres."""
    return np.array([self.distance * math.cos(self.angle),
                     self.distance * math.sin(self.angle)])


# The four source goals at distinct angles a quarter turn apart, g = G1, and g'
# halfway between G4 and G1 (strictly between them in angle, Sec. IV-B).
_DEG = math.pi / 180
FIXED_GOALS = {
    'G1': Goal('G1', 0 * _DEG),
    'G2': Goal('G2', 90 * _DEG),
    'G3': Goal('G3', 180 * _DEG),
    'G4': Goal('G4', -90 * _DEG),
    'g': Goal('g', 0 * _DEG),
    'g_prime': Goal('g_prime', -45 * _DEG),
}

RANDOM = 'random'
SOURCE_GOALS = ('G1', 'G2', 'G3', 'G4')
TARGET_GOALS = ('g', 'g_prime')
TASK_NAMES = tuple(FIXED_GOALS) + (RANDOM,)


def sample_goal(random: np.random.RandomState, distance_range) -> Goal:
  """Draws a goal uniformly in angle and in distance within `distance_range`."""
  lo, hi = distance_range
  return Goal(RANDOM, random.uniform(-math.pi, math.pi), random.uniform(lo, hi))


def nearest(goal_name, candidates, tolerance=1e-9):
  """The candidates whose fixed goal lies nearest to `goal_name`'s, ties all.

  The "right" sources of a target in the paper's sense (Sec. IV-B): for g,
  the source on G1; for g', which lies halfway between G1 and G4, both.

  Args:
    goal_name: a fixed goal's name, e.g. `g_prime`.
    candidates: fixed goal names, e.g. the source tasks' `G1` ... `G4`.
    tolerance: distances within it of the least count as ties (metres).

  Returns:
    The nearest candidates, in their given order.

  Raises:
    ValueError: for a name that is not a fixed goal.
  """
  for name in (goal_name, *candidates):
    if name not in FIXED_GOALS:
      raise ValueError(f'Unknown fixed goal {name!r}; valid: '
                       f'{", ".join(FIXED_GOALS)}.')
  xy = FIXED_GOALS[goal_name].xy
  dist = [float(np.linalg.norm(FIXED_GOALS[c].xy - xy)) for c in candidates]
  return tuple(c for c, d in zip(candidates, dist, strict=True)
               if d <= min(dist) + tolerance)

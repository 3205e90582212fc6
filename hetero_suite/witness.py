"""Witness joint configurations: proof that a task's goal can be reached.

A witness is a joint configuration with the fingertip inside the goal and no
arm-wall contact. `tests/test_suite.py` checks every witness in MuJoCo.
"""

import math

import numpy as np

from hetero_suite import arm


def fingertip_xy(qpos) -> np.ndarray:
  """Planar forward kinematics of the arm (the fingertip's x, y)."""
  qpos = np.asarray(qpos, dtype=np.float64)
  length = arm.link_length(qpos.shape[-1])
  headings = np.cumsum(qpos, axis=-1)
  return length * np.stack([np.cos(headings).sum(-1),
                            np.sin(headings).sum(-1)], axis=-1)


def witness_qpos(n_links: int, goal_xy) -> np.ndarray:
  """A joint configuration whose fingertip lies on the goal, or None.

  The straight arm along the goal's ray is tried first: it passes through the
  insert wall's slot, which is centred on that ray. Otherwise every non-base
  joint bends by the same angle, found by bisection, until the fingertip's
  distance from the base equals the goal's; the base joint then turns the
  fingertip onto the goal.

  Args:
    n_links: the number of links.
    goal_xy: the goal's (x, y).

  Returns:
    Joint angles of shape [n_links], or None if no such arc reaches the goal.
  """
  arm.check_n_links(n_links)
  goal_xy = np.asarray(goal_xy, dtype=np.float64)
  distance = float(np.linalg.norm(goal_xy))
  angle = math.atan2(goal_xy[1], goal_xy[0])
  straight = np.zeros(n_links)
  straight[0] = angle
  if arm.reached(np.linalg.norm(fingertip_xy(straight) - goal_xy)):
    return straight
  if n_links == 1:
    return None
  # With every joint bent by b the links are chords of one circle and the
  # fingertip's distance is l sin(N b / 2) / sin(b / 2), which shrinks
  # monotonically from REACH at b = 0 to 0 at b = 2 pi / N.
  def chord(bend):
    q = np.full(n_links, bend)
    q[0] = 0.0
    return float(np.linalg.norm(fingertip_xy(q)))
  lo, hi = 0.0, min(math.radians(arm.JOINT_LIMIT_DEG), 2 * math.pi / n_links)
  if not chord(hi) <= distance <= chord(lo):
    return None
  for _ in range(60):
    mid = (lo + hi) / 2
    lo, hi = (mid, hi) if chord(mid) > distance else (lo, mid)
  qpos = np.full(n_links, lo)
  qpos[0] = 0.0
  tip = fingertip_xy(qpos)
  qpos[0] = angle - math.atan2(tip[1], tip[0])
  return qpos

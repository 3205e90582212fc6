"""The N-link planar arm shared by the reacher and insert domains.

This module is the one source of truth for the arm: the MJCF model generated
in code (as dm_control's `swimmer.py` does for its N-body chain), the geometry
queries of `Physics`, and the episode logic of `ArmTask`. The observation,
reward and termination are pure numpy functions on arrays with any leading
batch shape, so that `hetero_suite.VectorEnv` computes exactly what the
dm_control task computes, from the same code.
"""

import collections
import functools
import math

from absl import logging
from dm_control import mujoco
from dm_control.rl import control
from dm_control.suite import base
from dm_control.suite import common
from lxml import etree
import numpy as np

from hetero_suite import goals as goals_lib

MIN_LINKS = 1
MAX_LINKS = 10

# Total length of the arm, base joint to fingertip, for every N (the prior
# art's 2-, 3- and 4-link insert arms all reach 0.2 m).
REACH = 0.2
LINK_RADIUS = 0.01
# Height of the arm's plane above the ground.
ARM_Z = 0.01
# Non-base joints are limited like dm_control's reacher wrist, so that a link
# never folds back onto its parent.
JOINT_LIMIT_DEG = 160.0
# The episode succeeds (and terminates) once the fingertip is this close to
# the goal's centre: 10% of the reach.
GOAL_RADIUS = 0.02

# Physics and control rates. Physics runs at 100 Hz so that contacts with the
# insert wall do not tunnel; the agent acts at 50 Hz, as dm_control's reacher.
PHYSICS_TIMESTEP = 0.01
CONTROL_TIMESTEP = 0.02
# 2 s at 50 Hz: 100 control steps per episode, the scale the paper's tables
# imply (Sec. IV-A, Table III).
DEFAULT_TIME_LIMIT = 2.0

# Motor torque at |ctrl| = 1, in N m.
MOTOR_GEAR = 0.05
JOINT_DAMPING = 0.005
JOINT_ARMATURE = 1e-3

# Contacts are frictionless (condim 1, set on every geom since MuJoCo takes
# the larger condim of a pair): a zero friction coefficient with the default
# condim 3 still adds a degenerate friction pyramid to the solver, and with
# it an arm pressed into the wall by PPO diverged about twice per 1000
# insert4 episodes; with condim 1, none did in 6000.

# Collision bits: links collide with the wall and with nothing else (no
# self-collision, as in dm_control's reacher).
_ARM_CONTYPE, _ARM_CONAFFINITY = 1, 0
_WALL_CONTYPE, _WALL_CONAFFINITY = 0, 1

_SKELETON = """
<mujoco model="arm">
  <include file="./common/visual.xml"/>
  <include file="./common/materials.xml"/>
  <option timestep="{timestep}"/>
  <asset>
    <!-- dm_control's skybox is 6 x 800 x 800 texels, 11.5 MB in every model
         copy: too much for a batch of hundreds of envs. -->
    <texture name="skybox" type="skybox" builtin="gradient" rgb1=".4 .6 .8"
             rgb2="0 0 0" width="64" height="64"/>
  </asset>
  <default>
    <joint type="hinge" axis="0 0 1" damping="{damping}" armature="{armature}"/>
    <motor gear="{gear}" ctrlrange="-1 1" ctrllimited="true"/>
    <geom contype="0" conaffinity="0" condim="1"/>
  </default>
  <worldbody>
    <light name="light" pos="0 0 1"/>
    <camera name="fixed" pos="0 0 .75" quat="1 0 0 0"/>
    <geom name="ground" type="plane" pos="0 0 0" size=".3 .3 10" material="grid"/>
    <geom name="root" type="cylinder" fromto="0 0 0 0 0 .02" size=".011" material="decoration"/>
    <geom name="goal" type="sphere" pos="0 0 {z}" size="{goal_radius}" material="target"/>
  </worldbody>
  <actuator/>
</mujoco>
"""


def link_length(n_links: int) -> float:
  """Length of each of the `n_links` equal links."""
  return REACH / n_links


def make_model(n_links: int, wall=None) -> str:
  """Generates the MJCF of an `n_links` planar arm, optionally with a wall.

  Args:
    n_links: number of links and hinge joints, in [MIN_LINKS, MAX_LINKS].
    wall: None for the reacher, or a `(distance, slot_width, half_length,
      thickness)` tuple for the insert domain's wall. The wall is a body
      `wall` whose pose the task sets each episode; it is drawn at angle 0.

  Returns:
    The model's XML string; assets come from `dm_control.suite.common.ASSETS`.
  """
  check_n_links(n_links)
  mjcf = etree.fromstring(_SKELETON.format(
      timestep=PHYSICS_TIMESTEP, damping=JOINT_DAMPING,
      armature=JOINT_ARMATURE, gear=MOTOR_GEAR, z=ARM_Z,
      goal_radius=GOAL_RADIUS))
  worldbody = mjcf.find('worldbody')
  actuator = mjcf.find('actuator')
  length = link_length(n_links)
  parent = worldbody
  pos = f'0 0 {ARM_Z}'
  for i in range(n_links):
    body = etree.SubElement(parent, 'body', name=f'link_{i}', pos=pos)
    joint = etree.SubElement(body, 'joint', name=f'joint_{i}')
    if i > 0:
      joint.set('limited', 'true')
      joint.set('range', f'{-JOINT_LIMIT_DEG} {JOINT_LIMIT_DEG}')
    etree.SubElement(
        body, 'geom', name=f'link_{i}', type='capsule',
        fromto=f'0 0 0 {length} 0 0', size=str(LINK_RADIUS), material='self',
        contype=str(_ARM_CONTYPE), conaffinity=str(_ARM_CONAFFINITY))
    etree.SubElement(actuator, 'motor', name=f'motor_{i}', joint=f'joint_{i}')
    parent, pos = body, f'{length} 0 0'
  tip = etree.SubElement(parent, 'body', name='fingertip', pos=pos)
  etree.SubElement(
      tip, 'geom', name='fingertip', type='sphere', size=str(LINK_RADIUS),
      material='effector', contype=str(_ARM_CONTYPE),
      conaffinity=str(_ARM_CONAFFINITY))
  # The second camera follows the arm: fixed to the base link, it looks down
  # from above the base and turns with the base joint.
  etree.SubElement(worldbody.find('body'), 'camera', name='follow',
                   pos='0 0 .6')
  if wall is not None:
    distance, slot_width, half_length, thickness = wall
    body = etree.SubElement(worldbody, 'body', name='wall', pos='0 0 0')
    # Two capsules leave the slot between them, centred on the goal's ray.
    # Capsules, not boxes: MuJoCo's capsule-capsule test is exact, while its
    # capsule-box test missed a link that crosses a thin box through its
    # middle (seen with mujoco 4.0.1), which would let a start cross the wall.
    inner, outer = slot_width / 2 + thickness / 2, half_length - thickness / 2
    for side, sign in (('left', 1), ('right', -1)):
      etree.SubElement(
          body, 'geom', name=f'wall_{side}', type='capsule',
          fromto=f'{distance} {sign * inner} {ARM_Z} '
                 f'{distance} {sign * outer} {ARM_Z}',
          size=str(thickness / 2), material='decoration',
          contype=str(_WALL_CONTYPE), conaffinity=str(_WALL_CONAFFINITY))
  else:
    mjcf.find('option').append(etree.Element('flag', contact='disable'))
  return etree.tostring(mjcf, pretty_print=True).decode()


def check_n_links(n_links) -> None:
  """Raises ValueError unless `n_links` is an int in [MIN_LINKS, MAX_LINKS]."""
  if (isinstance(n_links, bool) or not isinstance(n_links, (int, np.integer))
      or not MIN_LINKS <= n_links <= MAX_LINKS):
    raise ValueError(f'Number of links must be an integer in '
                     f'[{MIN_LINKS}, {MAX_LINKS}], got {n_links!r}.')


# Observation keys whose components are named by axis in the state spec
# (`goal/x`, `to_goal/z`); other keys are indexed by joint (`joint_sin/2`).
AXIS_NAMES = {'goal': ('x', 'y'), 'to_goal': ('x', 'y', 'z')}

# ---------------------------------------------------------------------------
# Pure functions of the task, shared with VectorEnv. Arrays may carry any
# leading batch shape.


def observation(qpos, fingertip, goal, qvel=None):
  """The observation of Table I: 2N + 5 dims, plus N velocities if given.

  Args:
    qpos: joint angles, shape [..., N]; joint 0 is the base joint.
    fingertip: fingertip position (x, y, z), shape [..., 3].
    goal: goal position (x, y, z), shape [..., 3].
    qvel: optional joint velocities, shape [..., N].

  Returns:
    An OrderedDict with `joint_cos` and `joint_sin` [..., N], `goal` [..., 2]
    (the goal's x and y), `to_goal` [..., 3] (fingertip minus goal) and, when
    `qvel` is given, `joint_vel` [..., N].
  """
  obs = collections.OrderedDict()
  obs['joint_cos'] = np.cos(qpos)
  obs['joint_sin'] = np.sin(qpos)
  obs['goal'] = np.array(goal[..., :2])
  obs['to_goal'] = fingertip - goal
  if qvel is not None:
    obs['joint_vel'] = np.array(qvel)
  return obs


def goal_distance(fingertip, goal):
  """Euclidean fingertip-goal distance, shape [...]."""
  return np.linalg.norm(fingertip - goal, axis=-1)


def reached(distance):
  """Whether the fingertip is inside the goal: success and termination."""
  return distance < GOAL_RADIUS


def reward(distance):
  """Sec. IV-A: minus the distance over the reach, +1 on reaching the goal.

  Normalising by `REACH` keeps the scale equal across N; with 100 control
  steps an episode's return lies in [-195, 1] (the fingertip is at most
  0.2 + 0.19 m from a goal, -1.95 a step).
  """
  distance = np.asarray(distance, dtype=np.float64)
  return -distance / REACH + reached(distance)


def termination_discount(distance):
  """dm_env discount on the final step: 0 on reaching the goal (a true
  termination, no bootstrap), NaN where the episode goes on."""
  return np.where(reached(distance), 0.0, np.nan)


# ---------------------------------------------------------------------------


def get_model_and_assets(n_links: int, wall=None):
  """Returns a tuple of the model XML string and its assets dict."""
  return make_model(n_links, wall), common.ASSETS


@functools.cache
def _compiled(physics_cls, model_fn, n_links):
  return physics_cls.from_xml_string(*model_fn(n_links))


def build_physics(physics_cls, model_fn, n_links):
  """A fresh `physics_cls` for `model_fn(n_links)`, with its own model.

  Compiling costs about 4x copying a compiled model, and a VectorEnv builds
  hundreds; every env gets its own copy because tasks move the goal (and the
  wall) in the model.
  """
  return _compiled(physics_cls, model_fn, n_links).copy(share_model=False)


class Physics(mujoco.Physics):
  """Physics of the N-link arm with geometry queries and divergence guard."""

  _diverged = False

  @property
  def n_links(self) -> int:
    return self.model.nu

  def joint_angles(self) -> np.ndarray:
    """Joint angles, base joint first."""
    return self.data.qpos[:self.n_links].copy()

  def joint_velocities(self) -> np.ndarray:
    return self.data.qvel[:self.n_links].copy()

  def fingertip_position(self) -> np.ndarray:
    """Fingertip position (x, y, z) in world coordinates."""
    return self.named.data.geom_xpos['fingertip'].copy()

  def goal_position(self) -> np.ndarray:
    """Goal centre (x, y, z) in world coordinates."""
    return self.named.data.geom_xpos['goal'].copy()

  def fingertip_to_goal_distance(self) -> float:
    return float(goal_distance(self.fingertip_position(),
                               self.goal_position()))

  def set_goal(self, xy) -> None:
    self.named.model.geom_pos['goal', :2] = xy

  def arm_wall_contacts(self) -> int:
    """Number of active contacts; only arm-wall pairs can collide."""
    return int(self.data.ncon)

  @property
  def diverged(self) -> bool:
    """Whether the last step diverged (its state was rolled back)."""
    return self._diverged

  def step(self, nstep: int = 1) -> None:
    """Steps the physics; a divergence rolls back and sets `diverged`.

    dm_control raises PhysicsError on a divergence, which would crash a long
    run; instead the pre-step state is restored, a warning is logged and the
    task ends the episode as a truncation (`ArmTask.get_termination`).
    """
    state = self.get_state()
    try:
      super().step(nstep)
    except control.PhysicsError as err:
      logging.warning('Physics diverged, ending the episode: %s', err)
      with self.reset_context():
        self.set_state(state)
      self._diverged = True

  def clear_divergence(self) -> None:
    self._diverged = False


class ArmTask(base.Task):
  """Reach a goal with the fingertip: the episode logic of both domains."""

  def __init__(self, goal_name: str, include_velocity: bool = False,
               random=None):
    """Initialises the task.

    Args:
      goal_name: one of `goals.TASK_NAMES`.
      include_velocity: whether the observation adds the N joint velocities.
      random: a `numpy.random.RandomState`, an integer seed, or None.

    Raises:
      ValueError: if `goal_name` is unknown.
    """
    if goal_name not in goals_lib.TASK_NAMES:
      raise ValueError(f'Unknown goal {goal_name!r}; valid goals: '
                       f'{", ".join(goals_lib.TASK_NAMES)}.')
    self._goal_name = goal_name
    self._include_velocity = bool(include_velocity)
    self._goal = goals_lib.FIXED_GOALS.get(goal_name)
    super().__init__(random=random)

  @property
  def goal(self) -> goals_lib.Goal:
    """The goal of the current episode."""
    return self._goal

  @goal.setter
  def goal(self, goal: goals_lib.Goal) -> None:
    # For `VectorEnv.set_state`: the goal is drawn at resets only, and the
    # model's goal (`place_goal`) is restored with it.
    self._goal = goal

  @property
  def include_velocity(self) -> bool:
    return self._include_velocity

  def random_goal_distance_range(self):
    return goals_lib.RANDOM_GOAL_DISTANCE

  def initialize_episode(self, physics):
    physics.clear_divergence()
    if self._goal_name == goals_lib.RANDOM:
      self._goal = goals_lib.sample_goal(
          self.random, self.random_goal_distance_range())
    self.place_goal(physics, self._goal)
    self.randomize_arm(physics)
    super().initialize_episode(physics)

  def place_goal(self, physics, goal):
    physics.set_goal(goal.xy)

  def randomize_arm(self, physics):
    """Samples the joint angles: base in [-pi, pi), others within limits."""
    physics.data.qpos[:] = sample_joint_angles(self.random, physics.n_links)
    physics.data.qvel[:] = 0

  def before_step(self, action, physics):
    action = check_action(action, physics.n_links)
    super().before_step(action, physics)

  def get_observation(self, physics):
    return observation(
        physics.joint_angles(), physics.fingertip_position(),
        physics.goal_position(),
        physics.joint_velocities() if self._include_velocity else None)

  def get_reward(self, physics):
    return float(reward(physics.fingertip_to_goal_distance()))

  def get_termination(self, physics):
    if physics.diverged:
      # The task did not end: a truncation (discount 1). A discount of 0
      # would reward diverging, since every step's reward is negative.
      return 1.0
    discount = termination_discount(physics.fingertip_to_goal_distance())
    return None if np.isnan(discount) else float(discount)

  def success(self, physics) -> bool:
    """An episode is a success iff it reached the goal."""
    return bool(reached(physics.fingertip_to_goal_distance()))


def sample_joint_angles(random, n_links, size=None):
  """Base angle uniform in [-pi, pi), other joints uniform within limits."""
  shape = (n_links,) if size is None else (size, n_links)
  limit = math.radians(JOINT_LIMIT_DEG)
  qpos = random.uniform(-limit, limit, size=shape)
  qpos[..., 0] = random.uniform(-math.pi, math.pi, size=shape[:-1])
  return qpos


def check_action(action, n_links):
  """Returns `action` as a float array, or raises ValueError.

  dm_control checks neither the shape nor finiteness of an action.
  """
  action = np.asarray(action, dtype=np.float64)
  if action.shape != (n_links,):
    raise ValueError(f'Action must have shape ({n_links},), got shape '
                     f'{action.shape}.')
  if not np.all(np.isfinite(action)):
    raise ValueError(f'Action must be finite, got {action}.')
  return action


class Environment(control.Environment):
  """dm_control's environment, with termination ahead of the time limit.

  `control.Environment` returns discount 1 on the time limit's step even if
  the task terminated on that step; reaching the goal on the last step would
  then look like a truncation and be bootstrapped. Here a termination's
  discount wins.
  """

  def step(self, action):
    time_step = super().step(action)
    if time_step.last() and time_step.discount == 1.0:
      discount = self._task.get_termination(self._physics)
      if discount is not None:
        time_step = time_step._replace(discount=discount)
    return time_step


def make_environment(physics, task, time_limit, environment_kwargs):
  """Wraps physics and task in an `Environment` at 50 Hz."""
  environment_kwargs = dict(environment_kwargs or {})
  environment_kwargs.setdefault('control_timestep', CONTROL_TIMESTEP)
  return Environment(physics, task, time_limit=time_limit,
                     **environment_kwargs)



_GOAL_TAGS = {
    'G1': ('source', 'fixed_goal'), 'G2': ('source', 'fixed_goal'),
    'G3': ('source', 'fixed_goal'), 'G4': ('source', 'fixed_goal'),
    'g': ('target', 'fixed_goal'), 'g_prime': ('target', 'fixed_goal'),
    goals_lib.RANDOM: ('random_goal',),
}


def add_goal_tasks(suite, make, domain):
  """Registers one task factory per goal name in a domain's `SUITE`.

  Every factory has dm_control's signature plus the number of links:
  `factory(n_links, time_limit=..., random=None, environment_kwargs=None,
  include_velocity=False)`, and is registered under the goal's name with the
  tags `source`, `target`, `fixed_goal` or `random_goal`.

  Args:
    suite: the domain's `containers.TaggedTasks`.
    make: `make(goal_name, n_links, time_limit, random, environment_kwargs,
      include_velocity)` that builds the environment.
    domain: the domain's name, for the docstrings.
  """
  for goal_name in goals_lib.TASK_NAMES:
    def factory(n_links, time_limit=DEFAULT_TIME_LIMIT, random=None,
                environment_kwargs=None, include_velocity=False,
                _goal_name=goal_name):
      return make(_goal_name, n_links, time_limit, random, environment_kwargs,
                  include_velocity)
    factory.__name__ = factory.__qualname__ = goal_name
    factory.__doc__ = f'Returns the N-link {domain} with goal {goal_name}.'
    suite.add(*_GOAL_TAGS[goal_name])(factory)

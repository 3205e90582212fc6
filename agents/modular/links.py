"""An arm's links read from its declared state names: the modular policies'
view of any N-link reacher or insert, with no per-task code.

Link i's own features are the dims named `joint_cos/i`, `joint_sin/i` (and
`joint_vel/i` where the task has velocities); link 0 is the base joint,
link N-1 the tip's. The dims `goal/*` and `to_goal/*` are global, and
every link's token gets all of them: the goal and the fingertip-to-goal
vector decide every joint's torque (the base joint moves the fingertip as
much as the tip joint does), and a feature given to one link only would
have to reach the others through messages of a fixed size. Link i's
action is `motor/i`.

The observation normaliser of a modular policy is per feature, shared
across links (`FeatureNormalizer`): `joint_cos` has one mean and variance
for all links, each global dim its own. So its statistics, like the
network's weights, do not depend on the link count: a 6-link arm sees no
dim that pretraining on 2- to 4-link arms never normalised.
"""

import functools
import re

import numpy as np
import torch

# The per-link features, in token order, and the global ones.
LINK_FEATURES = ('joint_cos', 'joint_sin', 'joint_vel')
GLOBAL_FEATURES = ('goal', 'to_goal')
_INDEXED = re.compile(r'^(?P<key>[a-z_]+)/(?P<index>\d+)$')


class LinkLayout:
  """Which observation dims belong to which link, and which are global.

  Attributes:
    task_id: the task, for messages.
    num_links: N.
    link_features: the per-link feature keys present, e.g. ('joint_cos',
      'joint_sin').
    link_index: int [N, F_link]; obs[..., link_index[i]] are link i's own
      features, in `link_features` order.
    global_names: the global dims' names, e.g. ('goal/x', ..., 'to_goal/z').
    global_index: int [G]; their obs indices.
    action_link: int [A]; the link of each action dim (`motor/i` -> i).
    feature_names: the normaliser's features: `link_features`, then
      `global_names` (the same for any link count).
    dim_feature: int [D]; each obs dim's feature (an index into
      `feature_names`).
  """

  def __init__(self, task):
    """Reads the layout from `task.state_names` and `task.action_names`.

    Raises:
      ValueError: one line, for names that give no links (no `joint_cos/i`),
        a per-link feature missing for some link, a dim that is neither a
        link's nor global, or an action that is not some link's `motor/i`.
    """
    self.task_id = task.task_id
    names = tuple(task.state_names)
    position = {n: k for k, n in enumerate(names)}
    links = sorted(int(m['index']) for m in map(_INDEXED.match, names)
                   if m and m['key'] == 'joint_cos')
    if not links:
      raise ValueError(
          f'{task.task_id} has no links a modular policy can read: its state '
          f'names give no joint_cos/i (got {", ".join(names[:6])}'
          f'{", ..." if len(names) > 6 else ""}).')
    n = self.num_links = len(links)
    if links != list(range(n)):
      raise ValueError(f'{task.task_id}: links must be joint_cos/0 .. '
                       f'joint_cos/{n - 1}, got indices {links}.')
    self.link_features = tuple(
        k for k in LINK_FEATURES if f'{k}/0' in position)
    missing = [f'{k}/{i}' for k in self.link_features for i in range(n)
               if f'{k}/{i}' not in position]
    if missing:
      raise ValueError(f'{task.task_id}: per-link dims {missing} are missing '
                       f'(each of {", ".join(self.link_features)} needs one '
                       f'dim per link).')
    self.link_index = np.array(
        [[position[f'{k}/{i}'] for k in self.link_features]
         for i in range(n)], dtype=np.int64)
    self.global_names = tuple(
        name for name in names if name.split('/')[0] in GLOBAL_FEATURES)
    self.global_index = np.array([position[g] for g in self.global_names],
                                 dtype=np.int64)
    used = set(self.link_index.ravel()) | set(self.global_index)
    unknown = [name for k, name in enumerate(names) if k not in used]
    if unknown:
      raise ValueError(
          f'{task.task_id}: state dims {unknown} are neither a link\'s '
          f'({", ".join(f"{k}/i" for k in LINK_FEATURES)}) nor global '
          f'({", ".join(f"{k}/*" for k in GLOBAL_FEATURES)}).')
    actions = [_INDEXED.match(a) for a in task.action_names]
    if not all(m and m['key'] == 'motor' and int(m['index']) < n
               for m in actions):
      raise ValueError(f'{task.task_id}: every action must be a link\'s '
                       f'motor/i (i < {n}), got {list(task.action_names)}.')
    self.action_link = np.array([int(m['index']) for m in actions],
                                dtype=np.int64)
    self.feature_names = self.link_features + self.global_names
    self.dim_feature = np.empty(len(names), dtype=np.int64)
    for f in range(len(self.link_features)):
      self.dim_feature[self.link_index[:, f]] = f
    self.dim_feature[self.global_index] = (
        len(self.link_features) + np.arange(len(self.global_names)))
    # The indices as tensors once, not on every forward.
    self._link_index = torch.as_tensor(self.link_index)
    self._global_index = torch.as_tensor(self.global_index)
    self._action_link = torch.as_tensor(self.action_link)

  @property
  def token_dim(self) -> int:
    """Features per link token: its own, then every global one."""
    return len(self.link_features) + len(self.global_names)

  def tokens(self, z: torch.Tensor) -> torch.Tensor:
    """Normalised observations [R, B, D] -> link tokens [R, B, N, F]."""
    own = z[..., self._link_index]                            # [R, B, N, Fl]
    shared = z[..., self._global_index]                       # [R, B, G]
    shared = shared.unsqueeze(-2).expand(*own.shape[:-1], shared.shape[-1])
    return torch.cat([own, shared], -1)

  def outputs(self, per_link: torch.Tensor, role: str) -> torch.Tensor:
    """Per-link outputs [R, B, N, H] -> the network's output.

    The actor's is [R, B, H * A], head h of action a at h * A + a (the mean
    heads, then a second head's if any, as the MLP's); the critic's [R, B,
    1] is the mean of the links' values (MetaMorph's).
    """
    if role == 'critic':
      return per_link.mean(-2)
    out = per_link[..., self._action_link, :]                  # [R, B, A, H]
    return out.transpose(-1, -2).reshape(*out.shape[:-2], -1)


def check_same_features(a: LinkLayout, b: LinkLayout) -> None:
  """Raises ValueError unless two layouts' tokens mean the same features
  (one set of weights can then serve both)."""
  if a.feature_names != b.feature_names:
    raise ValueError(f'{a.task_id} and {b.task_id} have other token features '
                     f'({", ".join(a.feature_names)} vs '
                     f'{", ".join(b.feature_names)}).')


@functools.cache
def position_codes(num_links: int, dim: int) -> torch.Tensor:
  """Fixed sinusoidal codes of each link's place [N, dim] (Vaswani et al.):
  half of them code its index from the base, half from the tip.

  Fixed, not learned, so that a link index that pretraining never saw (the
  6th link of an arm trained on 2 to 4) still has a code; both ends,
  because the base joint and the tip joint each play a part of their own.
  """
  if dim % 4:
    raise ValueError(f'position code dim must be a multiple of 4, got {dim}.')
  quarter = dim // 4
  freqs = 1.0 / (10.0 ** (torch.arange(quarter, dtype=torch.float32)
                          / max(quarter, 1)))
  index = torch.arange(num_links, dtype=torch.float32)
  codes = []
  for place in (index, num_links - 1 - index):
    angle = place[:, None] * freqs[None]
    codes += [torch.sin(angle), torch.cos(angle)]
  return torch.cat(codes, -1)


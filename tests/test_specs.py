"""State and action specs, and the correspondence between tasks (Sec. III-B)."""

import numpy as np
import pytest

import hetero_suite
from hetero_suite import StateSpec

ALL = hetero_suite.ALL_TASKS


def _spec(domain, task='g', **kw):
  return hetero_suite.state_spec(hetero_suite.load(domain, task,
                                                   task_kwargs=kw))


def test_names_follow_table_one():
  assert _spec('reacher2').names == (
      'joint_cos/0', 'joint_cos/1', 'joint_sin/0', 'joint_sin/1',
      'goal/x', 'goal/y', 'to_goal/x', 'to_goal/y', 'to_goal/z')
  env = hetero_suite.load('insert3', 'g')
  assert hetero_suite.action_spec(env).names == ('motor/0', 'motor/1',
                                                 'motor/2')


def test_flatten_matches_names():
  env = hetero_suite.load('reacher3', 'g', task_kwargs={'random': 0})
  spec = hetero_suite.state_spec(env)
  obs = env.reset().observation
  flat = spec.flatten(obs)
  assert flat.shape == (spec.size,)
  assert flat[spec.names.index('joint_sin/2')] == obs['joint_sin'][2]
  assert flat[spec.names.index('to_goal/x')] == obs['to_goal'][0]
  batched = {k: np.stack([v, v]) for k, v in obs.items()}
  np.testing.assert_array_equal(spec.flatten(batched), [flat, flat])
  with pytest.raises(ValueError, match='lacks key'):
    spec.flatten({'joint_cos': obs['joint_cos']})


def test_reacher3_to_reacher2_drops_the_extra_joint():
  src, tgt = _spec('reacher2'), _spec('reacher3')
  idx = hetero_suite.correspondence(src, tgt)
  # Hand-worked: reacher3 is cos0 cos1 cos2 sin0 sin1 sin2 gx gy tx ty tz.
  np.testing.assert_array_equal(idx, [0, 1, 3, 4, 6, 7, 8, 9, 10])
  vector = np.arange(11.0)
  np.testing.assert_array_equal(vector[idx], [0, 1, 3, 4, 6, 7, 8, 9, 10])


@pytest.mark.parametrize('source', ['reacher1', 'reacher2', 'reacher3'])
@pytest.mark.parametrize('target', sorted({d for d, _ in ALL}))
def test_correspondence_invariant(source, target):
  src, tgt = _spec(source), _spec(target)
  n_src = hetero_suite.parse_domain(source)[1]
  n_tgt = hetero_suite.parse_domain(target)[1]
  if n_src > n_tgt:
    with pytest.raises(ValueError, match=f'joint_cos/{n_tgt}'):
      hetero_suite.correspondence(src, tgt)
    return
  idx = hetero_suite.correspondence(src, tgt)
  assert tuple(np.asarray(tgt.names)[idx]) == src.names


def test_source_dim_the_target_lacks_is_named():
  with pytest.raises(ValueError, match='joint_vel/0'):
    hetero_suite.correspondence(_spec('reacher2', include_velocity=True),
                                _spec('reacher3'))


def test_user_mapping_overrides_names():
  src, tgt = _spec('reacher2'), _spec('reacher4')
  # Map the source's second joint onto the target's last joint.
  idx = hetero_suite.correspondence(
      src, tgt, mapping={'joint_cos/1': 'joint_cos/3',
                         'joint_sin/1': 'joint_sin/3'})
  names = np.asarray(tgt.names)[idx]
  assert names[1] == 'joint_cos/3' and names[3] == 'joint_sin/3'
  with pytest.raises(ValueError, match='nope'):
    hetero_suite.correspondence(src, tgt, mapping={'nope': 'goal/x'})
  with pytest.raises(ValueError, match='mapped to joint_cos/9'):
    hetero_suite.correspondence(src, tgt, mapping={'joint_cos/1':
                                                   'joint_cos/9'})


def test_action_correspondence():
  src = hetero_suite.action_spec(hetero_suite.load('reacher2', 'G1'))
  tgt = hetero_suite.action_spec(hetero_suite.load('insert4', 'g'))
  np.testing.assert_array_equal(hetero_suite.correspondence(src, tgt), [0, 1])


def test_duplicate_names_rejected():
  with pytest.raises(ValueError, match='a/0'):
    StateSpec(('a/0', 'a/0'))

"""The modular networks against references of their own equations: SMP's two
passes written out link by link on the concatenated inputs (and the
directions its messages travel), and the transformer's block against
`torch.nn.TransformerEncoderLayer` with the same weights."""

import numpy as np
import pytest
import torch
from torch import nn
from torch.nn import functional

import agents
from agents.modular import links
from agents.modular.smp import SMP
from agents.modular.transformer import Transformer

GLOBALS = ('goal/x', 'goal/y', 'to_goal/x', 'to_goal/y', 'to_goal/z')


def arm(n):
  """An n-link arm's names as the reachers give them (every cos, every sin,
  then the global dims): no environment needed to read its links."""
  names = ([f'joint_cos/{i}' for i in range(n)]
           + [f'joint_sin/{i}' for i in range(n)] + list(GLOBALS))
  return agents.TaskInfo(f'arm{n}/g', tuple(names),
                         tuple(f'motor/{i}' for i in range(n)))


def _generators(seeds=(0, 1)):
  return [torch.Generator().manual_seed(s) for s in seeds]


def _scramble(net, seed=0):
  """Every parameter random, the zero-initialised biases included, so that
  a bias read from the wrong layer (or not at all) shows."""
  g = torch.Generator().manual_seed(seed)
  with torch.no_grad():
    for p in net.parameters():
      p.copy_(0.3 * torch.randn(p.shape, generator=g))
  return net


def _affine(layer, r, x):
  """Run r's affine map of a `BatchedLinear` ([R, in, out] weight)."""
  return x @ layer.weight[r] + layer.bias[r, 0]


def smp_reference(net, z, layout):
  """SMP's equations (smp.py's docstring), link by link, per run, on the
  concatenated inputs: m_up_i = tanh(f_up([x_i, m_up_{i+1}])) from the tip
  (m_up_N = 0) to the root; h_i = f_down([x_i, m_up_i, m_down_{i-1}]) from
  the root (m_down_{-1} = 0) to the tip, m_down_i = tanh(W_msg h_i), the
  output W_out h_i. f_up has a ReLU between its layers, f_down after each.

  Returns:
    [R, B, N, out_per_link].
  """
  tokens = layout.tokens(z)
  r_count, b, n, _ = tokens.shape
  out = []
  for r in range(r_count):
    x = tokens[r]
    child = torch.zeros(b, net.message)
    up = [None] * n
    for i in reversed(range(n)):
      h = torch.cat([x[:, i], child], -1)
      for k, layer in enumerate(net.up):
        h = _affine(layer, r, h)
        if k < len(net.up) - 1:
          h = torch.relu(h)
      child = up[i] = torch.tanh(h)
    parent = torch.zeros(b, net.message)
    per_link = []
    for i in range(n):
      h = torch.cat([x[:, i], up[i], parent], -1)
      for layer in net.down:
        h = torch.relu(_affine(layer, r, h))
      parent = torch.tanh(_affine(net.down_message, r, h))
      per_link.append(_affine(net.down_out, r, h))
    out.append(torch.stack(per_link, 1))
  return torch.stack(out)


def _encoder_layer(net, block, r):
  """torch's pre-norm encoder layer with run r's weights of `block`: ReLU,
  no dropout, norms of scale 1 and shift 0 (the block's have none)."""
  d = net.d_model
  layer = nn.TransformerEncoderLayer(
      d, net.heads, dim_feedforward=block['ff1'].weight.shape[-1],
      dropout=0.0, activation='relu', batch_first=True, norm_first=True)
  with torch.no_grad():
    # torch keeps [out, in] weights; q, k and v stacked in in_proj, as qkv.
    layer.self_attn.in_proj_weight.copy_(block['qkv'].weight[r].T)
    layer.self_attn.in_proj_bias.copy_(block['qkv'].bias[r, 0])
    layer.self_attn.out_proj.weight.copy_(block['proj'].weight[r].T)
    layer.self_attn.out_proj.bias.copy_(block['proj'].bias[r, 0])
    for mine, theirs in (('ff1', layer.linear1), ('ff2', layer.linear2)):
      theirs.weight.copy_(block[mine].weight[r].T)
      theirs.bias.copy_(block[mine].bias[r, 0])
  return layer.eval()


def transformer_reference(net, z, layout):
  """transformer.py's docstring: embed each link's token, add its fixed
  position code, torch's pre-norm encoder layer(s), a final norm without a
  learned scale, a linear output per link.

  Returns:
    [R, B, N, out_per_link].
  """
  tokens = layout.tokens(z)
  n = tokens.shape[2]
  out = []
  with torch.no_grad():
    for r in range(tokens.shape[0]):
      x = _affine(net.embed, r, tokens[r]) + links.position_codes(
          n, net.d_model)
      for block in net.blocks:
        x = _encoder_layer(net, block, r)(x)
      x = functional.layer_norm(x, (net.d_model,))
      out.append(_affine(net.head, r, x))
  return torch.stack(out)


def reference(net, z, layout):
  """The network's output ([R, B, out]) by its reference equations."""
  ref = smp_reference if isinstance(net, SMP) else transformer_reference
  return layout.outputs(ref(net, z, layout), net.role)


def _inputs(layout, runs=2, batch=3, seed=0):
  rng = np.random.default_rng(seed)
  return torch.as_tensor(rng.normal(size=(runs, batch, len(
      layout.dim_feature))), dtype=torch.float32)


# -- SMP -----------------------------------------------------------------------

@pytest.mark.parametrize('role,out_per_link', [('actor', 2), ('critic', 1)])
def test_smp_is_its_equations_on_every_link_count(role, out_per_link):
  # Built for 6 links, run on 1, 2, 3 and 6: one set of weights serves every
  # link of every arm; a weight per link index, messages sent the wrong
  # way, the split first layers' parts swapped, a missing bias or the
  # critic's mean over links taken otherwise would each differ.
  _assert_reference_on_every_arm(_scramble(SMP(
      _generators(), links.LinkLayout(arm(6)), role, out_per_link, 1.0)))


def _assert_reference_on_every_arm(net):
  """`net`, built for 6 links, equals `reference` on arms of 1, 2, 3 and 6
  links, all runs and (through `forward_runs`) run 1 alone: run 1's
  weights, not run 0's."""
  for n in (1, 2, 3, 6):
    layout = links.LinkLayout(arm(n))
    z = _inputs(layout, seed=n)
    with torch.no_grad():
      torch.testing.assert_close(net(z, layout=layout),
                                 reference(net, z, layout),
                                 rtol=1e-5, atol=1e-5)
      torch.testing.assert_close(
          net.forward_runs(z[1:], torch.tensor([1]), layout=layout),
          reference(net, z, layout)[1:], rtol=1e-5, atol=1e-5)


def _dependence(net, layout):
  """[N, N] bool: whether link i's output moves with link j's own features
  (its joint's cos and sin; the global dims reach every link's token)."""
  z = _inputs(layout, runs=1, batch=1, seed=4)[0, 0]
  jac = torch.autograd.functional.jacobian(
      lambda x: net.per_link(x[None, None], layout=layout)[0, 0, :, 0], z)
  own = torch.as_tensor(layout.link_index)                       # [N, F]
  return (jac[:, own] != 0).any(-1).numpy()                      # [N, N]


def test_smp_messages_run_bottom_up_from_the_tip_and_top_down_from_the_root():
  # Link 0 is the base, link N-1 the tip (links.py). Bottom-up alone (f_down
  # blind to its parent's message), link i sees links i..N-1: the
  # chain from it to the tip. Top-down alone (f_down blind to the
  # bottom-up message), link i sees links 0..i: the chain from the root.
  # Both, every link sees every link. A bottom-up pass run from the root,
  # or a top-down one from the tip, would flip a triangle.
  layout = links.LinkLayout(arm(5))
  net = SMP(_generators([3]), layout, 'critic', 1, 1.0)
  f, m = layout.token_dim, net.message
  assert _dependence(net, layout).all()
  parent = net.down[0].weight.detach().clone()
  with torch.no_grad():
    net.down[0].weight[:, f + m:] = 0.0            # The parent's message.
  np.testing.assert_array_equal(_dependence(net, layout),
                                np.triu(np.ones((5, 5), bool)))
  with torch.no_grad():
    net.down[0].weight.copy_(parent)
    net.down[0].weight[:, f:f + m] = 0.0           # The bottom-up message.
  np.testing.assert_array_equal(_dependence(net, layout),
                                np.tril(np.ones((5, 5), bool)))


# -- the transformer -----------------------------------------------------------

@pytest.mark.parametrize('layers', [1, 2])
def test_transformer_is_torchs_pre_norm_encoder_on_every_link_count(layers):
  # The block as torch's TransformerEncoderLayer(norm_first=True, ReLU) with
  # the same weights: post-norm, another activation, heads split another
  # way, the residuals dropped or a position code gone would each differ.
  _assert_reference_on_every_arm(_scramble(Transformer(
      _generators(), links.LinkLayout(arm(6)), 'actor', 1, 1.0,
      layers=layers)))


def test_transformer_critic_averages_the_links_values():
  net = _scramble(Transformer(_generators(), links.LinkLayout(arm(3)),
                              'critic', 1, 1.0))
  layout = links.LinkLayout(arm(3))
  z = _inputs(layout)
  with torch.no_grad():
    values = transformer_reference(net, z, layout)              # [R, B, 3, 1]
    torch.testing.assert_close(net(z), values.mean(2), rtol=1e-5, atol=1e-5)

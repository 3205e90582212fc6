"""SMP's shared modular policy (Huang, Mordatch and Pathak, ICML 2020), for
R runs at once.

One module per direction, shared by every link of every arm:
- bottom-up, tip to root: link i's message m_up_i = f_up(x_i, m_up_{i+1})
  (the tip's child message is 0), so m_up_i summarises the chain from link
  i to the tip;
- top-down, root to tip: link i's trunk h_i = f_down(x_i, m_up_i,
  m_down_{i-1}) (the root's parent message is 0) gives its output (the
  action's mean, or its value) and the message m_down_i to its child.

Each module has `LAYERS` = 2 linear layers with `HIDDEN` = 32 units
between them (f_down's second layer is its two heads, the message and the
output): per link and direction about a tenth of Table II's whole-body
MLP, so that six links in two passes cost a few MLPs, the 2-core budget
(docs/performance.md).

x_i is link i's token (`links.LinkLayout.tokens`). Messages have
`MESSAGE` = 32 dims (the issue's size; SMP's own code uses 32 too) and
pass through tanh: bounded, so that a chain longer than any pretraining saw
does not compound their scale. The critic is the same network with one
output per link, averaged over the links (MetaMorph's per-limb values).
Every layer holds one weight per run (`networks.BatchedLinear`): R runs in
one matmul, each from its own generator, as the MLP.
"""

import math

import torch
from torch import nn

from agents import networks

MESSAGE = 32
HIDDEN = 32
LAYERS = 2


def _linear(layer, x, runs):
  """`layer` on x [R, B, in] (or on the runs `runs` [U] alone)."""
  weight, bias = layer.weight, layer.bias
  if runs is not None:
    weight, bias = weight[runs], bias[runs]
  return torch.baddbmm(bias, x, weight)


class SMP(nn.Module):
  """Bottom-up then top-down message passing along the arm's chain."""

  def __init__(self, generators, layout, role, out_per_link, out_gain,
               hidden=HIDDEN, num_layers=LAYERS, message=MESSAGE):
    """Builds f_up and f_down.

    Args:
      generators: one torch.Generator per run.
      layout: the arm's `links.LinkLayout` (another with the same features
        may be passed to `forward`).
      role: 'actor' (one output per head and action) or 'critic' (a value).
      out_per_link: outputs per link (the actor's heads; 1 for the critic).
      out_gain: the orthogonal gain of the output layer (CleanRL's 0.01 for
        the policy mean, 1 for the value).
      hidden: units of the modules' hidden layers.
      num_layers: linear layers of f_up, and of f_down with its heads.
      message: message dims.
    """
    super().__init__()
    if num_layers < 2:
      raise ValueError(f'SMP needs num_layers >= 2, got {num_layers}.')
    self.layout, self.role, self.message = layout, role, message
    f, m, relu_gain = layout.token_dim, message, math.sqrt(2)
    up_dims = [f + m] + [hidden] * (num_layers - 1) + [m]
    self.up = nn.ModuleList(
        networks.BatchedLinear(generators, a, b,
                               relu_gain if k < num_layers - 1 else 1.0)
        for k, (a, b) in enumerate(zip(up_dims[:-1], up_dims[1:], strict=True)))
    down_dims = [f + 2 * m] + [hidden] * (num_layers - 1)
    self.down = nn.ModuleList(
        networks.BatchedLinear(generators, a, b, relu_gain)
        for a, b in zip(down_dims[:-1], down_dims[1:], strict=True))
    self.down_message = networks.BatchedLinear(generators, hidden, m, 1.0)
    self.down_out = networks.BatchedLinear(generators, hidden, out_per_link,
                                           out_gain)

  def per_link(self, z, runs=None, layout=None):
    """Each link's outputs [R, B, N, out_per_link] on inputs z [R, B, D].

    The first layer of each module is split by its inputs: the tokens' part
    (and, top-down, the bottom-up messages' part) is one matmul over all
    links at once, so that the loops along the chain hold only what must be
    sequential, the message inputs. The same function as concatenating the
    inputs, in fewer and larger products.
    """
    layout = layout or self.layout
    tokens = layout.tokens(z)
    r, b, n, f = tokens.shape
    m = self.message

    def weights(layer):
      w, bias = layer.weight, layer.bias
      return (w, bias) if runs is None else (w[runs], bias[runs])

    def over_links(x, w, bias=None):  # [R, B, N, in] @ [R, in, out]
      flat = x.reshape(r, b * n, x.shape[-1])
      out = torch.bmm(flat, w) if bias is None else torch.baddbmm(bias, flat,
                                                                  w)
      return out.reshape(r, b, n, -1)

    # Bottom-up, tip to root. (split and unbind, not slices: their
    # gradients are one concatenation, not a zero-filled tensor per slice.)
    w0, b0 = weights(self.up[0])
    w_token, w_child = torch.split(w0, [f, m], 1)
    pre = torch.unbind(over_links(tokens, w_token, b0), 2)
    rest = [weights(layer) for layer in self.up[1:]]
    message = tokens.new_zeros(r, b, m)
    up = [None] * n
    for i in reversed(range(n)):
      x = torch.baddbmm(pre[i], message, w_child)
      for w, bias in rest:
        x = torch.baddbmm(bias, torch.relu(x), w)
      message = up[i] = torch.tanh(x)
    # Top-down, root to tip: the bottom-up messages are all known now.
    w0, b0 = weights(self.down[0])
    w_token, w_up, w_parent = torch.split(w0, [f, m, m], 1)
    pre = torch.unbind(over_links(tokens, w_token, b0) + over_links(
        torch.stack(up, 2), w_up), 2)
    rest = [weights(layer) for layer in self.down[1:]]
    w_msg, b_msg = weights(self.down_message)
    message = tokens.new_zeros(r, b, m)
    hidden = []
    for i in range(n):
      x = torch.relu(torch.baddbmm(pre[i], message, w_parent))
      for w, bias in rest:
        x = torch.relu(torch.baddbmm(bias, x, w))
      hidden.append(x)
      if i < n - 1:
        message = torch.tanh(torch.baddbmm(b_msg, x, w_msg))
    w_out, b_out = weights(self.down_out)
    return over_links(torch.stack(hidden, 2), w_out, b_out)

  def forward(self, z, layout=None):
    layout = layout or self.layout
    return layout.outputs(self.per_link(z, layout=layout), self.role)

  def forward_runs(self, z, runs, layout=None):
    """The networks of the runs `runs` [U] alone: z [U, B, D]."""
    layout = layout or self.layout
    return layout.outputs(self.per_link(z, runs, layout), self.role)

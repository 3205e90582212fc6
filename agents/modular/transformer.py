"""A transformer over link tokens (AMORPHEUS, Kurin et al. ICLR 2021;
MetaMorph, Gupta et al. ICLR 2022), small enough for 2 cores, R runs at once.

Each link's token (`links.LinkLayout.tokens`) is embedded to `D_MODEL` = 32
dims, plus a fixed code of its place in the chain (`links.position_codes`:
sinusoids of its index from the base and from the tip). A link's place
enters because attention alone is blind to order: without it the base
joint and the tip joint, whose torques do very different things, would
differ only through their angles. The codes are fixed rather than learned
(MetaMorph learns them) so that links beyond the pretraining's longest arm
get codes too. Then `LAYERS` = 1 pre-norm encoder block (`HEADS` = 2
heads of self-attention over the links, a ReLU feed-forward of `FFN` = 64
units), a final norm, and a linear output per link; the critic averages
the links' values, as the SMP critic. Norms carry no learned scale (one
per run would add nothing here but parameters). The sizes are the 2-core
budget's (docs/performance.md): one block, because attention over the
links, a tiny product per (run, state, head), costs most of the time.
"""

import math

import torch
from torch import nn
from torch.nn import functional

from agents import networks
from agents.modular import links
from agents.modular.smp import _linear

D_MODEL = 32
HEADS = 2
LAYERS = 1
FFN = 64


class Transformer(nn.Module):
  """Self-attention over the arm's links."""

  def __init__(self, generators, layout, role, out_per_link, out_gain,
               hidden=FFN, d_model=D_MODEL, heads=HEADS, layers=LAYERS):
    super().__init__()
    if d_model % heads or d_model % 4:
      raise ValueError(f'd_model must divide by heads and by 4, got '
                       f'{d_model}, {heads}.')
    self.layout, self.role = layout, role
    self.d_model, self.heads = d_model, heads
    gain, relu_gain = 1.0, math.sqrt(2)
    self.embed = networks.BatchedLinear(generators, layout.token_dim,
                                        d_model, gain)
    self.blocks = nn.ModuleList()
    for _ in range(layers):
      self.blocks.append(nn.ModuleDict({
          'qkv': networks.BatchedLinear(generators, d_model, 3 * d_model,
                                        gain),
          'proj': networks.BatchedLinear(generators, d_model, d_model, gain),
          'ff1': networks.BatchedLinear(generators, d_model, hidden,
                                        relu_gain),
          'ff2': networks.BatchedLinear(generators, hidden, d_model, gain),
      }))
    self.head = networks.BatchedLinear(generators, d_model, out_per_link,
                                       out_gain)

  def per_link(self, z, runs=None, layout=None):
    """Each link's outputs [R, B, N, out_per_link] on inputs z [R, B, D]."""
    layout = layout or self.layout
    tokens = layout.tokens(z)
    r, b, n, f = tokens.shape
    d, h = self.d_model, self.heads
    x = _linear(self.embed, tokens.reshape(r, b * n, f), runs)
    x = (x.reshape(r, b, n, d) + links.position_codes(n, d)).reshape(
        r, b * n, d)
    for block in self.blocks:
      y = functional.layer_norm(x, (d,))
      qkv = _linear(block['qkv'], y, runs).reshape(r, b, n, 3, h, d // h)
      q, k, v = qkv.permute(3, 0, 1, 4, 2, 5)            # each [R, B, h, N, dh]
      att = functional.scaled_dot_product_attention(q, k, v)
      att = att.permute(0, 1, 3, 2, 4).reshape(r, b * n, d)
      x = x + _linear(block['proj'], att, runs)
      y = functional.layer_norm(x, (d,))
      x = x + _linear(block['ff2'],
                      torch.relu(_linear(block['ff1'], y, runs)), runs)
    out = _linear(self.head, functional.layer_norm(x, (d,)), runs)
    return out.reshape(r, b, n, -1)

  def forward(self, z, layout=None):
    layout = layout or self.layout
    return layout.outputs(self.per_link(z, layout=layout), self.role)

  def forward_runs(self, z, runs, layout=None):
    """The networks of the runs `runs` [U] alone: z [U, B, D]."""
    layout = layout or self.layout
    return layout.outputs(self.per_link(z, runs, layout), self.role)

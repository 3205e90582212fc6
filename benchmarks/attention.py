"""The transformer's attention in three forms, as ratios to the one it uses.

    python -m benchmarks.attention [--runs=20] [--states=256] [--links=6] \
        [--repeats=5]

Times the forward and backward of self-attention over the links at the
shape of one of the transformer's minibatches (`runs` x `states` x
`HEADS` heads x `links` tokens of `D_MODEL / HEADS` dims; by default the
ladder's 6-link arm), in the three forms below, interleaved `repeats`
times, best time of each, on one thread (a sweep's worker has one core):

- `sdpa`: `torch.nn.functional.scaled_dot_product_attention`, what
  `agents/modular/transformer.py` calls;
- `matmul`: softmax(q k^T / sqrt(d)) v with batched matmuls;
- `broadcast`: the same products as elementwise multiplies and sums over
  broadcast axes, no matmul: the links are so few that a tiny matmul per
  (run, state, head) costs more than the arithmetic.

It prints each form's time, its ratio to `sdpa`, and its largest
difference from `sdpa`'s outputs and input gradients (0 means the same
bits, so the shipped scores would not move). A benchmark, never a test.
"""

import math
import time

from absl import app
from absl import flags
import torch
from torch.nn import functional

from agents.modular import transformer

_RUNS = flags.DEFINE_integer('runs', 20, 'Batched runs.')
_STATES = flags.DEFINE_integer('states', 256, 'States per minibatch.')
_LINKS = flags.DEFINE_integer('links', 6, 'Links (tokens).')
_REPEATS = flags.DEFINE_integer('repeats', 5, 'Interleaved repeats.')


def sdpa(q, k, v):
  return functional.scaled_dot_product_attention(q, k, v)


def matmul(q, k, v):
  scores = q @ k.transpose(-1, -2) / math.sqrt(q.shape[-1])
  return torch.softmax(scores, -1) @ v


def broadcast(q, k, v):
  # [..., N, 1, d] * [..., 1, N, d] summed over d: every (query, key) pair.
  scores = (q.unsqueeze(-2) * k.unsqueeze(-3)).sum(-1) / math.sqrt(
      q.shape[-1])
  weights = torch.softmax(scores, -1)
  return (weights.unsqueeze(-1) * v.unsqueeze(-3)).sum(-2)


FORMS = {'sdpa': sdpa, 'matmul': matmul, 'broadcast': broadcast}


def run_form(form, qkv):
  """(seconds, outputs, input gradient) of one forward and backward."""
  qkv.grad = None
  start = time.perf_counter()
  q, k, v = qkv.permute(3, 0, 1, 4, 2, 5)      # As the transformer splits.
  out = form(q, k, v)
  out.sum().backward()
  return time.perf_counter() - start, out.detach(), qkv.grad.clone()


def main(argv):
  del argv
  torch.set_num_threads(1)
  heads, d_model = transformer.HEADS, transformer.D_MODEL
  gen = torch.Generator().manual_seed(0)
  qkv = torch.randn(_RUNS.value, _STATES.value, _LINKS.value, 3, heads,
                    d_model // heads, generator=gen, requires_grad=True)
  best = {name: math.inf for name in FORMS}
  results = {}
  for _ in range(_REPEATS.value):
    for name, form in FORMS.items():
      seconds, out, grad = run_form(form, qkv)
      best[name] = min(best[name], seconds)
      results[name] = (out, grad)
  ref_out, ref_grad = results['sdpa']
  print(f'attention over {_LINKS.value} links, {_RUNS.value} runs x '
        f'{_STATES.value} states x {heads} heads, forward and backward, '
        'one thread (best of each):')
  for name in FORMS:
    out, grad = results[name]
    diff = max((out - ref_out).abs().max().item(),
               (grad - ref_grad).abs().max().item())
    print(f'  {name:10s} {best[name] * 1e3:8.1f} ms  '
          f'x sdpa {best[name] / best["sdpa"]:.2f}  '
          f'max difference from sdpa {diff:.1e}')


if __name__ == '__main__':
  app.run(main)

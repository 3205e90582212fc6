"""The report's figures: learning curves and source selection.

- `curves.png`: averaged reward and success over the budget (each run's
  20-point curve, episodes binned by their start), PPO the black reference
  line, a band of the 95% interval of the mean (the paper's Figs. 8-22).
- `selection.png`: one small panel per (target, method) of a transfer
  method, a row per target: each source's share of the selections (APGT's
  updates, PTF's option choices), smoothed, with the target's right sources
  (those on its goal's nearest, `results.right_sources`) drawn bold (the
  paper's Figs. 13, 15, ..., 23).
"""

import os

import numpy as np

from hetero_suite import atomic

_DPI = 90
SUCCESS_LIMITS = (0.0, 1.0)
GREY = _GREY = '#cccccc'  # Rows drawn for context.
# Panels of 1.3 x 1.05 in: nine across are ~1,150 px at 90 dpi.
PANEL = (1.3, 1.05)
_MAX_COLS = 9
_BAND = ('shaded: 95% interval of the mean over runs (mean ± 1.96 standard '
         'errors);\neach point: a run\'s mean over 5% of its episodes, '
         'ordered by when they began')


def pyplot():
  """matplotlib.pyplot on the Agg backend (no display needed)."""
  import logging  # pylint: disable=import-outside-toplevel
  import matplotlib  # pylint: disable=import-outside-toplevel
  # Its font cache's first build logs at INFO, which absl prints as a
  # stray `I1221 ... generated new fontManager` line among the results.
  logging.getLogger('matplotlib.font_manager').setLevel(logging.WARNING)
  matplotlib.use('Agg')
  import matplotlib.pyplot as plt  # pylint: disable=import-outside-toplevel
  return plt


def is_ppo(method):
  """Whether a row or curve label names PPO (`ppo`, `ppo [workdir]`)."""
  return method.split(' [')[0] == 'ppo'


# One colour per method in every figure: the shipped methods in a fixed
# order, any other by a stable hash of its name; PPO is always black.
_METHOD_ORDER = ('apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75', 'apgt_a1', 'ptf',
                 'finetune', 'kickstart', 'source_policy', 'distill',
                 'shaping', 'ppo_smp', 'ppo_transformer',
                 'modular_zeroshot_smp', 'modular_zeroshot_transformer',
                 'modular_finetune_smp', 'modular_finetune_transformer')
_PALETTE = ('#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
            '#e377c2', '#7f7f7f', '#bcbd22', '#17becf', '#393b79', '#637939',
            '#a55194', '#636363', '#7b4173', '#01665e',
            # Any other method's, by a stable hash of its name.
            '#e6550d', '#31a354', '#756bb1', '#636363', '#fd8d3c',
            '#74c476', '#9e9ac8', '#d6616b')


def method_color(method):
  """The colour of `method` (a label such as `kickstart [mine]` too)."""
  base = base_label(method)
  if base == 'ppo':
    return 'black'
  if base in _METHOD_ORDER:
    return _PALETTE[_METHOD_ORDER.index(base)]
  # A stable hash (Python's own is salted per process).
  code = sum((k + 1) * ord(c) for k, c in enumerate(base))
  return _PALETTE[len(_METHOD_ORDER) + code % (len(_PALETTE)
                                                - len(_METHOD_ORDER))]


def save(fig, path):
  """Writes `fig` as a PNG atomically and closes it."""
  with atomic.atomic_open(path, 'wb') as f:
    fig.savefig(f, format='png', dpi=_DPI, bbox_inches='tight')
  pyplot().close(fig)


def method_order(labels):
  """`labels` in the figures' order: PPO first, then the shipped methods as
  `_METHOD_ORDER` lists them, then any other by name; the labels of one
  method from several inputs (`kickstart [a]`, `kickstart [b]`) together."""
  def key(label):
    base = base_label(label)
    if base == 'ppo':
      rank = -1
    elif base in _METHOD_ORDER:
      rank = _METHOD_ORDER.index(base)
    else:
      rank = len(_METHOD_ORDER)
    return rank, base, label
  return sorted(labels, key=key)


def base_label(label):
  """The method a label names (`kickstart [mine]` -> `kickstart`)."""
  return label.split(' [')[0].split(' (')[0]


def _suffix(label):
  """The input a label names, if any (`kickstart [mine]` -> ` [mine]`)."""
  return label[len(label.split(' [')[0]):]


def band(data, clip=None):
  """(mean, low, high) over the runs of [R, points] (their curves, each
  point already a mean over 5% of the budget); low and high the 95%
  interval of the mean, held to `clip` (success is a rate: a band past 0
  or 1 only misleads)."""
  data = np.asarray(data, dtype=float)
  mean = data.mean(0)
  half = 1.96 * data.std(0) / np.sqrt(max(1, data.shape[0]))
  low, high = mean - half, mean + half
  if clip is not None:
    low, high = np.clip(low, *clip), np.clip(high, *clip)
  return mean, low, high


def curve_limits(kind, bands):
  """The y limits of a target's `kind` ('success' or 'reward') panels
  showing `bands` [(mean, low, high)]: success always [0, 1], so that
  panels and figures compare and an all-zero curve reads as zero; reward
  the bands' range with a 5% margin."""
  if kind == 'success':
    return SUCCESS_LIMITS
  low = min(float(np.min(b[1])) for b in bands)
  high = max(float(np.max(b[2])) for b in bands)
  margin = 0.05 * (high - low) or 1.0
  return low - margin, high + margin


class Grid:
  """Small panels, one per (target, panel) pair: a row per target and a
  column per panel, or the other way round where there are more targets
  than panels (8 targets of 3 methods: 3 rows of 8, not 8 of 3), so that the
  figure stays low; wrapped after `_MAX_COLS` columns (chunk after chunk of
  columns, each with all the rows) so that it stays ~1,200 px wide."""

  def __init__(self, targets, panels, width, height,
               xlabel='learning episode'):
    plt = pyplot()
    self.xlabel = xlabel
    self.flip = len(targets) > len(panels)
    rows, cols = (panels, targets) if self.flip else (targets, panels)
    ncols = min(len(cols), _MAX_COLS)
    chunks = [cols[i:i + ncols] for i in range(0, len(cols), ncols)]
    nrows = len(chunks) * len(rows)
    # A figure of few panels (a one-target run) would be a stamp: larger
    # panels, up to 2.2 times, where there are fewer than four across.
    scale = min(2.2, max(1.0, 4 / ncols))
    width, height = width * scale, height * scale
    self.fig, axes = plt.subplots(
        nrows, ncols, squeeze=False, layout='constrained',
        figsize=(width * ncols + 0.9, height * nrows + 0.9))
    self._cells = {}  # (row item, col item): (ax, figure row, chunk, col)
    for c, chunk in enumerate(chunks):
      for r, row in enumerate(rows):
        for k, col in enumerate(chunk):
          self._cells[(row, col)] = (axes[c * len(rows) + r, k],
                                     c * len(rows) + r, c, k)
    self._used = set()
    self._all = list(axes.ravel())

  def ax(self, target, panel):
    """The panel of (target, panel), marked as drawn."""
    key = (panel, target) if self.flip else (target, panel)
    self._used.add(key)
    return self._cells[key][0]

  def finish(self, panel_name, all_x, y_per_target=False):
    """Turns the undrawn panels off and labels the drawn ones as a table:
    each column's name over its top panel in each chunk and each row's on
    its first panel, a target's in black and a panel's as
    `panel_name(panel)` gives it, (text, colour); tick labels only on the
    outer panels (x on all where `all_x`: the x ranges differ; y on all
    where `y_per_target` and the targets run across)."""
    drawn = [self._cells[key] + key for key in self._used]
    for ax in self._all:
      if not any(ax is d[0] for d in drawn):
        ax.axis('off')
    first, top, bottom = {}, {}, {}
    for ax, i, c, k, row, col in drawn:
      if i not in first or k < first[i][1]:
        first[i] = (ax, k, row)
      if (c, k) not in top or i < top[(c, k)][1]:
        top[(c, k)] = (ax, i, col)
      if (c, k) not in bottom or i > bottom[(c, k)][1]:
        bottom[(c, k)] = (ax, i, k)
    for ax, *_ in drawn:
      ax.tick_params(labelsize=7, labelbottom=all_x,
                     labelleft=self.flip and y_per_target)
    for ax, _, row in first.values():
      ax.tick_params(labelleft=True)
      text, colour = panel_name(row) if self.flip else (row, 'black')
      ax.set_ylabel(text, fontsize=8, color=colour,
                    fontweight='bold' if self.flip else 'normal')
    for ax, _, col in top.values():
      text, colour = (col, 'black') if self.flip else panel_name(col)
      ax.set_title(text, fontsize=8, color=colour,
                   fontweight='normal' if self.flip else 'bold')
    for ax, *_ in bottom.values():
      ax.tick_params(labelbottom=True)
    # The x label once, on the bottom-left panel: a figure-wide one
    # collides with the legend below the grid.
    ax = max(bottom.values(), key=lambda b: (b[1], -b[2]))[0]
    ax.set_xlabel(self.xlabel, fontsize=7, loc='left')


def budget_percent(points):
  """Each part's middle, in % of the budget (2.5, ..., 97.5 for 20)."""
  return (np.arange(points) + 0.5) * 100 / points


def reward_path(path):
  """Where `plot_curves` writes the reward curves beside the success ones
  at `path`: `curves.png` -> `curves_reward.png`."""
  root, ext = os.path.splitext(path)
  return root + '_reward' + (ext or '.png')


def curves_figure(curves, kind='success'):
  """The figure of `plot_curves` for `kind` ('success' or 'reward')."""
  column = {'reward': 0, 'success': 1}[kind]
  clip = SUCCESS_LIMITS if kind == 'success' else None
  targets = sorted(curves)
  labels = method_order({m for t in targets for m in curves[t]})
  ppos = [m for m in labels if is_ppo(m)]
  # A panel per method read against PPO; PPO alone where it is all there is.
  panels = [m for m in labels if not is_ppo(m)] or ppos
  grid = Grid(targets, panels, PANEL[0], PANEL[1],
              xlabel='% of the budget (episodes by their start)')
  greyed = False
  for target in targets:
    bands = {m: band(curves[target][m][column], clip) for m in curves[target]}
    limits = curve_limits(kind, list(bands.values()))
    own_ppos = [m for m in ppos if m in bands]
    for panel in panels:
      if panel not in bands:
        continue
      ax = grid.ax(target, panel)
      # Its own input's PPO where several inputs are compared.
      reference = next((p for p in own_ppos if _suffix(p) == _suffix(panel)),
                       own_ppos[0] if own_ppos else None)
      for method, (mean, _, _) in bands.items():
        if method not in (panel, reference):
          greyed = True
          ax.plot(budget_percent(len(mean)), mean, color=_GREY,
                  linewidth=0.8, zorder=1)
      for method in dict.fromkeys([reference, panel]):
        if method is None:
          continue
        mean, low, high = bands[method]
        x = budget_percent(len(mean))
        ppo = is_ppo(method)
        color = method_color(method)
        ax.fill_between(x, low, high, color=color, linewidth=0,
                        alpha=0.10 if ppo else 0.22, zorder=2)
        # Unclipped: a curve at 0 or 1 stays visible on the frame.
        ax.plot(x, mean, color=color, linestyle='--' if ppo else '-',
                linewidth=1.3 if ppo else 1.5, zorder=4 if ppo else 3,
                clip_on=False)
      ax.set_ylim(*limits)
      ax.set_xlim(0, 100)
      if kind == 'success':
        ax.set_yticks([0, 0.5, 1])
      ax.grid(alpha=0.25, linewidth=0.5)
  grid.finish(lambda m: (m, method_color(m)), all_x=False,
              y_per_target=kind == 'reward')
  fig = grid.fig
  what = 'success rate' if kind == 'success' else 'reward'
  fig.suptitle(f'Averaged {what} over training: each panel one method'
               + (' against PPO (black dashed)' if ppos else '')
               + (', the other methods in grey' if greyed else ''),
               fontsize=9, x=0.01, ha='left')
  # One legend for the figure, below the grid: the colour key every
  # figure shares (the panels' titles wear the same colours).
  bases = list(dict.fromkeys(base_label(m) for m in labels))
  handles = [_line(b) for b in bases]
  names = ['ppo (the reference)' if b == 'ppo' else b for b in bases]
  if greyed:
    handles.append(_line(None))
    names.append('the other methods')
  fig.legend(handles, names, loc='outside lower center', fontsize=7,
             ncol=legend_columns(len(names)), frameon=False, title=_BAND,
             title_fontsize=7)
  return fig


def legend_columns(n):
  """Columns for a legend of `n` entries: one row up to 11 (the shipped
  methods' and 'the other methods'), else rows of even length."""
  rows = -(-n // 11)
  return -(-n // rows)


def _line(method):
  """A legend handle: `method`'s line, or the grey of the others (None)."""
  from matplotlib.lines import Line2D  # pylint: disable=import-outside-toplevel
  if method is None:
    return Line2D([], [], color=_GREY, linewidth=1.5)
  return Line2D([], [], color=method_color(method), linewidth=1.5,
                linestyle='--' if is_ppo(method) else '-')


def plot_curves(curves, path):
  """curves: {target: {method: (returns [R, E], success [R, E])}}.

  Writes the success curves to `path` and the reward curves to
  `reward_path(path)`, each a grid of small multiples: a row per target, a
  panel per method (coloured) against PPO (black dashed), the other
  methods in light grey. Ten methods in one panel are a tangle and their
  bands hide one another; one method per panel reads at a glance, and the
  grey field still places it among the rest. Success and reward apart keep
  an 8-target figure compact."""
  save(curves_figure(curves, 'success'), path)
  save(curves_figure(curves, 'reward'), reward_path(path))



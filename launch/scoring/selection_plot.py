"""The report's source-selection figure: per target and method, the share
of updates that chose each source, the right sources marked."""

import numpy as np

from launch.scoring import plots
from launch.scoring import results as results_lib


def smooth(x, window):
  """Trailing moving average over `window` along the last axis of [R, E]
  (the first values average what there is, the edge repeated)."""
  if window <= 1:
    return x
  kernel = np.ones(window) / window
  padded = np.pad(x, ((0, 0), (window - 1, 0)), mode='edge')
  return np.apply_along_axis(lambda r: np.convolve(r, kernel, 'valid'), 1,
                             padded)


def overlapping(shares, tolerance=0.01, share_of_points=0.25):
  """Whether two of the curves [S, E] lie on each other (within
  `tolerance`) above 0 over at least `share_of_points` of the episodes:
  drawn plainly, the last one drawn would hide the others there (PTF's
  equal shares). Curves that meet at 0, the sources not chosen, are read
  as such without their colours."""
  shares = np.asarray(shares, dtype=float)
  for i in range(len(shares)):
    for j in range(i + 1, len(shares)):
      close = (np.abs(shares[i] - shares[j]) <= tolerance) & (
          shares[i] > 0.05)
      if np.mean(close) >= share_of_points:
        return True
  return False


# Dash length (points) of the curves of a panel where they overlap.
_DASH = 3.0


def title(methods):
  """The figure's title, from the methods it plots: what a share counts."""
  counts = []
  for method in methods:
    base = plots.base_label(method)
    what = ("PTF's option choices" if base == 'ptf' else
            "APGT's updates" if base.startswith('apgt') else
            f"{base}'s choices")
    if what not in counts:
      counts.append(what)
  return f"Each source's share of the selections ({', '.join(counts)})"


def selection_figure(selection):
  """The figure of `plot_selection`."""
  targets = sorted({t for t, _ in selection})
  methods = plots.method_order({m for _, m in selection})
  grid = plots.Grid(targets, methods, plots.PANEL[0], plots.PANEL[1])
  # A source keeps its colour across the rows (the targets share sources).
  sources = sorted({s for src, _ in selection.values() for s in src})
  # Dark2, not the methods' tab10: a source is no method.
  colours = plots.pyplot().get_cmap('Dark2').colors
  colour = {s: colours[k % len(colours)] for k, s in enumerate(sources)}
  lengths = set()
  for (target, method), (names, shares) in selection.items():
    right = results_lib.right_sources(target, names)
    shares = np.asarray(shares, dtype=float)
    shares = smooth(shares.T, max(1, shares.shape[0] // 20))
    x = np.arange(1, shares.shape[1] + 1)
    lengths.add(len(x))
    ax = grid.ax(target, method)
    # Where curves lie on each other (PTF's equal shares), each is dashed
    # in turn, so that every colour shows along the shared line.
    dashed = overlapping(shares)
    for k, (src, share) in enumerate(zip(names, shares, strict=True)):
      style = ((k * _DASH, (_DASH, _DASH * (len(names) - 1)))
               if dashed and len(names) > 1 else '-')
      ax.plot(x, share, color=colour[src], clip_on=False, linestyle=style,
              linewidth=2.4 if src in right else 1.0,
              zorder=3 if src in right else 2)
    ax.set_ylim(0, 1)
    ax.set_yticks([0, 0.5, 1])
    ax.set_xlim(1, max(2, len(x)))
    ax.grid(alpha=0.25, linewidth=0.5)
  # PTF picks an option per step, the others a source per update.
  grid.finish(lambda m: (m + (' (options)' if plots.base_label(m) == 'ptf' else ''),
                         plots.method_color(m)), all_x=len(lengths) > 1)
  fig = grid.fig
  fig.suptitle(title(methods), fontsize=9, x=0.01, ha='left')
  from matplotlib.lines import Line2D  # pylint: disable=import-outside-toplevel
  handles = [Line2D([], [], color=colour[s], linewidth=1.5) for s in sources]
  handles.append(Line2D([], [], color='0.3', linewidth=2.4))
  names = sources + ['bold: a right source of the panel\'s target']
  fig.legend(handles, names, loc='outside lower center', fontsize=7,
             ncol=plots.legend_columns(len(names)), frameon=False,
             title='shares are moving averages over 5% of the episodes; the '
             'right sources are those on the goal nearest the target\'s',
             title_fontsize=7)
  return fig


def plot_selection(selection, path):
  """selection: {(target, method): (sources, shares [E, S])}.

  A grid like the curves': a row per target, a panel per method, each
  source in the colour it has in every row."""
  plots.save(selection_figure(selection), path)

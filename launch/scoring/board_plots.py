"""The board's figures: leaderboard.png (rankings and performance profiles,
by the board's `rank_by`), leaderboard_curves.png (the top rows' learning
curves beside PPO's) and leaderboard_cost.png (area and final success
against cost, with the Pareto fronts)."""

import multiprocessing
import os
import sys

import numpy as np

from launch.scoring import board
from launch.scoring import board_render
from launch.scoring import metrics as metrics_lib
from launch.scoring import names as names_lib
from launch.scoring import plots


# The colours of the rows the curves and profiles draw (`board.curve_rows`),
# in their order: distinct within a panel, where the methods' own colours
# (`plots.method_color`) repeat across 28 rows.
_CURVE_COLORS = ('#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd',
                 '#8c564b', '#e377c2', '#17becf', '#bcbd22', '#7f7f7f')


def curve_colors(rows):
  """{method: colour} of `board.curve_rows(rows)`, in every panel the same:
  MLP PPO black, the others `_CURVE_COLORS` in order."""
  return {r['method']: 'black' if r['method'] == 'ppo'
          else _CURVE_COLORS[k % len(_CURVE_COLORS)]
          for k, r in enumerate(board.curve_rows(rows))}


def _axis_label(b):
  return f'{board_render.LABELS[b["rank_by"]]}, aggregate IQM (95% CI)' + (
      f' at success {b["threshold"]:g}; lower is better'
      if b['rank_by'] in metrics_lib.LOWER_IS_BETTER else '')


def plot(boards, path):
  """Per ranked tier: each method's IQM and interval, and the performance
  profiles, the rows of the curves figure in its colours with their bands
  and the rest in grey; your rows in bold, and your entries that are not
  ranked named beneath."""
  plt = plots.pyplot()
  shown = [b for b in boards if b['rows']]
  height = max(3.2, 0.32 * max(len(b['rows']) for b in shown) + 1.2)
  fig, axes = plt.subplots(len(shown), 2, squeeze=False,
                           figsize=(11.5, height * len(shown)),
                           gridspec_kw={'width_ratios': [1, 1.15]})
  for (ax, ax_p), b in zip(axes, shown, strict=True):
    rows = b['rows']
    y = np.arange(len(rows))[::-1]
    colors = curve_colors(rows)
    for yk, r in zip(y, rows, strict=True):
      color = colors.get(r['method'], '#999999')
      point, lo, hi = r[b['rank_by']]
      ax.plot([lo, hi], [yk, yk], color=color, linewidth=6, alpha=0.55,
              solid_capstyle='butt')
      # A dot as well, so that a row at 0 (or 1) shows past the axis edge.
      ax.plot([point], [yk], marker='|', markersize=14, color='black',
              clip_on=False)
      ax.plot([point], [yk], marker='o', markersize=3, color=color,
              clip_on=False, zorder=3)
    ax.set_yticks(y)
    ax.set_yticklabels([f'{r["method"]}  (group {r["group"]})'
                        if r['group'] is not None else
                        f'{r["method"]}  (ungrouped)' for r in rows],
                       fontsize=8)
    for label, r in zip(ax.get_yticklabels(), rows, strict=True):
      if r['yours']:
        label.set_fontweight('bold')
    ax.set_xlim(0, 1)
    # Your entries that are not ranked, named under the ranking, so that
    # the figure shows where they went.
    yours = [m for m, u in b['unranked'].items() if u['yours']]
    if yours:
      ax.text(0, -0.16, 'not ranked (see leaderboard.md): ' + ', '.join(yours),
              transform=ax.transAxes, fontsize=8, fontweight='bold',
              va='top')
    ax.set_xlabel(_axis_label(b), fontsize=9)
    ax.set_title(f'{b["tier"]} tier ({b["protocol"]} protocol)'
                 + ('' if b.get('budget_check', True) else
                    '\n--nobudget_check: any budget ranked'), fontsize=10,
                 loc='left', color='black' if b.get('budget_check', True)
                 else 'firebrick')
    ax.grid(axis='x', alpha=0.3)
    taus = np.asarray(b['thresholds'])
    # The rows of the curves figure in colour, with their bands (PPO
    # dashed); the rest in grey, so that the panel stays readable.
    for r in rows:
      if r['method'] not in colors:
        ax_p.plot(taus, b['profiles'][r['method']], color=plots.GREY,
                  linewidth=0.8, zorder=1)
    for m, color in colors.items():
      r = next(x for x in rows if x['method'] == m)
      ppo = names_lib.same_network_ppo(r['base_method']) == m
      ax_p.plot(taus, b['profiles'][m], color=color,
                linestyle='--' if ppo else '-',
                linewidth=2.4 if r['yours'] else 1.5, label=m, zorder=3)
      lo, hi = b['profile_bands'][m]
      ax_p.fill_between(taus, lo, hi, color=color, alpha=0.12, linewidth=0)
    ax_p.plot([], [], color=plots.GREY, linewidth=0.8,
              label=f'the other {len(rows) - len(colors)} rows')
    ax_p.set_xlim(0, 1)
    ax_p.set_ylim(0, 1)
    if b['rank_by'] in metrics_lib.LOWER_IS_BETTER:
      ax_p.set_xlabel('fraction of the budget tau', fontsize=9)
      ax_p.set_ylabel(f'fraction of runs at {b["threshold"]:g} before tau',
                      fontsize=9)
    else:
      ax_p.set_xlabel(f'{board_render.LABELS[b["rank_by"]]} level tau',
                      fontsize=9)
      ax_p.set_ylabel('fraction of runs above tau', fontsize=9)
    ax_p.set_title('performance profiles (95% bands)', fontsize=10,
                   loc='left')
    ax_p.legend(fontsize=7, frameon=False, loc='center left',
                bbox_to_anchor=(1.02, 0.5))
  fig.tight_layout()
  plots.save(fig, path)


# The cost figure's name boxes: an axes about 300 points high for success 0
# to 1 and 390 across, 6.5-point names about 4 points a character and 8 a
# line.
AXES_HIGH, AXES_WIDE, CHAR, LINE = 300, 390, 4.0, 8 / 300


def _labelled(points, front, names=None, dx=0.22, dy=0.03, span_y=1.0):
  """{index: (offset in points, alignment)} of the (cost, success)
  `points` to name: the Pareto front's first, then the others by
  success. A name is a box one line high (`LINE`, in success) and
  `names[k]`'s length wide (`CHAR` points a character, on an axes
  `AXES_WIDE` points across the points' log10 span; `dx` without
  `names`), beside its point at one of `places`. A front row is always
  named, at the first place whose box meets no other name's (above
  right, below right, above left, below left, then further above or
  below); where none is free, above right. Any other row is named only
  above right, where that box meets no name and no named point lies
  within `dx` (log10 of the cost) and `dy` (success) of it, so that the
  crowd near 1x is not overprinted. `span_y` is the success axis's span
  (its top, from 0): the boxes and `dy` scale with it."""
  places = (((4, 3), 'left'), ((4, -9), 'left'), ((-4, 3), 'right'),
            ((-4, -9), 'right'), ((4, 13), 'left'), ((4, -19), 'left'))
  logs = [float(np.log10(p[0])) for p in points]
  span = max(logs) - min(logs) + 0.3  # The axes' margins, about.
  def width(k):
    return dx if names is None else len(names[k]) * CHAR * span / AXES_WIDE

  def box(k, c):
    (_, oy), align = places[c]
    x0 = logs[k] if align == 'left' else logs[k] - width(k)
    return x0, x0 + width(k), points[k][1] + oy / AXES_HIGH * span_y

  def clash(k, c, j):
    a0, a1, ay = box(k, c)
    b0, b1, by = box(j, named[j])
    return a0 < b1 and b0 < a1 and abs(ay - by) < LINE * span_y

  order = list(front) + sorted((k for k in range(len(points))
                                if k not in front),
                               key=lambda k: -points[k][1])
  named = {}  # index: place
  for k in order:
    free = [c for c in range(len(places))
            if not any(clash(k, c, j) for j in named)]
    if k in front:
      named[k] = free[0] if free else 0
    elif 0 in free and not any(
        abs(logs[k] - logs[j]) <= dx
        and abs(points[k][1] - points[j][1]) <= dy * span_y
        for j in named):
      named[k] = 0
  return {k: places[c] for k, c in named.items()}


COST_METRICS = ('area', 'final')  # The cost figure's panels, per tier.


def plot_cost(boards, path):
  """Per tier with measured costs, a row of panels: each ranked row's area
  and final success (IQM and interval) against its cost ratio to MLP PPO,
  on a log scale, with the Pareto front (no row cheaper and at least as
  good) drawn and its rows named in bold. Returns False, writing nothing,
  where no row has a cost."""
  shown = [b for b in boards if any(r.get('cost') for r in b['rows'])]
  if not shown:
    return False
  plt = plots.pyplot()
  fig, axes = plt.subplots(len(shown), len(COST_METRICS), squeeze=False,
                           figsize=(6.6 * len(COST_METRICS), 5.4 * len(shown)))
  for ax, (b, metric) in zip(axes.ravel(), [(b, m) for b in shown
                                            for m in COST_METRICS],
                             strict=True):
    rows = [r for r in b['rows'] if r.get('cost')]
    points = [(r['cost'], r[metric][0]) for r in rows]
    front = board.pareto_front(points)
    # The success axis up to a little above the best interval (a tier whose
    # rows stay under 0.4 is not squeezed into the bottom of 0 to 1).
    top = min(1.0, np.ceil(max(r[metric][2] for r in rows) * 11) / 10)
    named = _labelled(points, front, [r['method'] for r in rows],
                      span_y=top)
    for k, r in enumerate(rows):
      color = plots.method_color(r['method'])
      x, y = points[k]
      ax.errorbar([x], [y], yerr=[[y - r[metric][1]], [r[metric][2] - y]],
                  fmt='o', color=color, markersize=5, capsize=2,
                  linewidth=1)
      if k in named:
        offset, align = named[k]
        ax.annotate(r['method'], (x, y), xytext=offset, ha=align,
                    textcoords='offset points', fontsize=6.5,
                    fontweight='bold' if k in front else 'normal')
    if len(named) < len(rows):
      ax.text(0.01, 0.98, f'{len(rows) - len(named)} rows unnamed where '
              'their names would overlap (leaderboard.md has each)',
              transform=ax.transAxes, fontsize=6.5, ha='left', va='top',
              color='#555555')
    fx = [points[k][0] for k in front]
    fy = [points[k][1] for k in front]
    ax.step(fx + [max(p[0] for p in points) * 1.15], fy + [fy[-1]],
            where='post', color='black', linewidth=1, alpha=0.6,
            label='Pareto front')
    ax.set_xscale('log')
    # Plain ratios on the log axis (0.5, 1, 2, ...), not powers of ten.
    ticks = [t for t in (0.25, 0.5, 1, 2, 3, 5, 8, 12, 20)
             if min(p[0] for p in points) / 1.3 <= t
             <= max(p[0] for p in points) * 1.3]
    ax.set_xticks(ticks, [f'{t:g}x' for t in ticks])
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_ylim(0, top)
    ax.set_xlabel('cost per env step, x MLP PPO (log; python -m '
                  'benchmarks.cost)', fontsize=9)
    ax.set_ylabel(f'{board_render.LABELS[metric]}, aggregate IQM (95% CI)',
                  fontsize=9)
    ax.set_title(f'{b["tier"]} tier: {board_render.LABELS[metric]} against '
                 'cost', fontsize=10, loc='left')
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=8, frameon=False, loc='lower right')
  fig.tight_layout()
  plots.save(fig, path)
  return True


def plot_curves(boards, path):
  """Per ranked tier, a panel of learning curves: the aggregate IQM of
  success in each phase (at its midpoint, in % of the budget) with its
  95% band, for `board.curve_rows`; PPO dashed, your rows bold."""
  plt = plots.pyplot()
  shown = [b for b in boards if b['rows']]
  fig, axes = plt.subplots(1, len(shown), squeeze=False,
                           figsize=(6.2 * len(shown), 5.6))
  x = metrics_lib.MIDPOINTS * 100
  for ax, b in zip(axes[0], shown, strict=True):
    for r in board.curve_rows(b['rows']):
      curve = np.asarray(r['curve'])
      ppo = names_lib.same_network_ppo(r['base_method']) == r['method']
      color = curve_colors(b['rows'])[r['method']]
      ax.fill_between(x, curve[:, 1], curve[:, 2], color=color, alpha=0.12,
                      linewidth=0)
      ax.plot(x, curve[:, 0], color=color, marker='o', markersize=3,
              linestyle='--' if ppo else '-',
              linewidth=2.4 if r['yours'] else 1.5,
              label=f'{r["method"]}'
                    + (' (yours)' if r['yours'] and not r['method'].endswith(
                        ')') else '')
                    + f' ({board_render.LABELS[b["rank_by"]]} '
                    f'{r[b["rank_by"]][0]:.2f})')
    ax.axhline(b['threshold'], color='#888888', linewidth=0.8, linestyle=':')
    ax.text(1, b['threshold'], f' threshold {b["threshold"]:g}',
            fontsize=7, color='#555555', va='bottom')
    ax.set_xlim(0, 100)
    ax.set_ylim(0, 1)
    ax.set_xlabel('% of the budget (each phase at its middle)', fontsize=9)
    ax.set_ylabel('success, aggregate IQM per phase (95% CI)', fontsize=9)
    ax.set_title(f'{b["tier"]} tier: the first {board.TOP_CURVES} by '
                 f'{board_render.LABELS[b["rank_by"]]}, PPO per network '
                 'dashed', fontsize=10, loc='left')
    ax.grid(alpha=0.3)
    # Under the panel, where it hides no curve.
    ax.legend(fontsize=7, frameon=False, loc='upper left',
              bbox_to_anchor=(0, -0.13), ncol=2)
  fig.tight_layout()
  plots.save(fig, path)


def _can_fork():
  """Whether a forked process can draw beside this one: Linux (fork is
  unsafe on macOS and absent on Windows) with a second core."""
  cores = (len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity')
           else os.cpu_count() or 1)
  return sys.platform.startswith('linux') and cores > 1


def write_figures(boards, out):
  """Writes leaderboard.png, leaderboard_curves.png and (where rows have a
  cost) leaderboard_cost.png into `out`; returns the names written.

  The ranking figure is drawn here while a forked process draws the other
  two: matplotlib's text layout is most of the board's time and runs on
  one core, so on two the figures take 1.9 s instead of 3.6 (measured on
  the shipped board). Each file is written atomically (`plots.save`), so
  a failed figure leaves no partial file.

  Raises:
    RuntimeError: where the forked process fails (its error is above).
  """
  names = ['leaderboard.png', 'leaderboard_curves.png']
  if any(r.get('cost') for b in boards for r in b['rows']):
    names.append('leaderboard_cost.png')

  def others():
    plot_curves(boards, os.path.join(out, 'leaderboard_curves.png'))
    plot_cost(boards, os.path.join(out, 'leaderboard_cost.png'))

  plots.pyplot()  # Imported once, before the fork, for both processes.
  child = None
  if _can_fork():
    child = multiprocessing.get_context('fork').Process(target=others)
    child.start()
  plot(boards, os.path.join(out, 'leaderboard.png'))
  if child is None:
    others()
  else:
    child.join()
    if child.exitcode != 0:
      raise RuntimeError(f'drawing {", ".join(names[1:])} failed (exit code '
                         f'{child.exitcode}); the error is above.')
  return names

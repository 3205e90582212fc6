"""The board's figures: leaderboard.png (rankings and performance profiles)
and leaderboard_cost.png (success against cost, with the Pareto front)."""

import numpy as np

from launch.scoring import board
from launch.scoring import plots


def plot(boards, path):
  """Per ranked tier: each method's IQM and interval, and the performance
  profiles with their bands; your rows in bold, and your entries that are
  not ranked named beneath."""
  plt = plots.pyplot()
  shown = [b for b in boards if b['rows']]
  height = max(3.2, 0.32 * max(len(b['rows']) for b in shown) + 1.2)
  fig, axes = plt.subplots(len(shown), 2, squeeze=False,
                           figsize=(11.5, height * len(shown)),
                           gridspec_kw={'width_ratios': [1, 1.15]})
  for (ax, ax_p), b in zip(axes, shown, strict=True):
    rows = b['rows']
    y = np.arange(len(rows))[::-1]
    for yk, r in zip(y, rows, strict=True):
      color = plots.method_color(r['method'])
      lo, hi = r['final'][1], r['final'][2]
      ax.plot([lo, hi], [yk, yk], color=color, linewidth=6, alpha=0.55,
              solid_capstyle='butt')
      ax.plot([r['final'][0]], [yk], marker='|', markersize=14,
              color='black')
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
    ax.set_xlabel('final success, aggregate IQM (95% CI)', fontsize=9)
    ax.set_title(f'{b["tier"]} tier ({b["protocol"]} protocol)', fontsize=10,
                 loc='left')
    ax.grid(axis='x', alpha=0.3)
    taus = np.asarray(b['thresholds'])
    for r in rows:
      m = r['method']
      ppo = plots.is_ppo(m)
      color = plots.method_color(m)
      ax_p.plot(taus, b['profiles'][m], color=color,
                linestyle='--' if ppo else '-',
                linewidth=2.4 if r['yours'] else (1.8 if ppo else 1.2),
                label=m, zorder=3 if ppo or r['yours'] else 2)
      lo, hi = b['profile_bands'][m]
      ax_p.fill_between(taus, lo, hi, color=color, alpha=0.10, linewidth=0)
    ax_p.set_xlim(0, 1)
    ax_p.set_ylim(0, 1)
    ax_p.set_xlabel('final success level tau', fontsize=9)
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


def _labelled(points, front, names=None, dx=0.22, dy=0.03):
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
  crowd near 1x is not overprinted."""
  places = (((4, 3), 'left'), ((4, -9), 'left'), ((-4, 3), 'right'),
            ((-4, -9), 'right'), ((4, 13), 'left'), ((4, -19), 'left'))
  logs = [float(np.log10(p[0])) for p in points]
  span = max(logs) - min(logs) + 0.3  # The axes' margins, about.
  def width(k):
    return dx if names is None else len(names[k]) * CHAR * span / AXES_WIDE

  def box(k, c):
    (_, oy), align = places[c]
    x0 = logs[k] if align == 'left' else logs[k] - width(k)
    return x0, x0 + width(k), points[k][1] + oy / AXES_HIGH

  def clash(k, c, j):
    a0, a1, ay = box(k, c)
    b0, b1, by = box(j, named[j])
    return a0 < b1 and b0 < a1 and abs(ay - by) < LINE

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
        abs(logs[k] - logs[j]) <= dx and abs(points[k][1] - points[j][1]) <= dy
        for j in named):
      named[k] = 0
  return {k: places[c] for k, c in named.items()}


def plot_cost(boards, path):
  """Per tier with measured costs: each ranked row's final success (IQM
  and interval) against its cost ratio to MLP PPO, on a log scale, with
  the Pareto front (no row cheaper and at least as good) drawn and its
  rows named in bold. Returns False, writing nothing, where no row has a
  cost."""
  shown = [b for b in boards if any(r.get('cost') for r in b['rows'])]
  if not shown:
    return False
  plt = plots.pyplot()
  fig, axes = plt.subplots(1, len(shown), squeeze=False,
                           figsize=(6.6 * len(shown), 5.4))
  for ax, b in zip(axes[0], shown, strict=True):
    rows = [r for r in b['rows'] if r.get('cost')]
    points = [(r['cost'], r['final'][0]) for r in rows]
    front = board.pareto_front(points)
    named = _labelled(points, front, [r['method'] for r in rows])
    for k, r in enumerate(rows):
      color = plots.method_color(r['method'])
      x, y = points[k]
      ax.errorbar([x], [y], yerr=[[y - r['final'][1]], [r['final'][2] - y]],
                  fmt='o', color=color, markersize=5, capsize=2,
                  linewidth=1)
      if k in named:
        offset, align = named[k]
        ax.annotate(r['method'], (x, y), xytext=offset, ha=align,
                    textcoords='offset points', fontsize=6.5,
                    fontweight='bold' if k in front else 'normal')
    if len(named) < len(rows):
      ax.text(0.99, 0.08, f'{len(rows) - len(named)} rows unnamed where '
              'their names would overlap (leaderboard.md has each)',
              transform=ax.transAxes, fontsize=6.5, ha='right',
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
    ax.set_ylim(0, 1)
    ax.set_xlabel('cost per env step, x MLP PPO (log; python -m '
                  'benchmarks.cost)', fontsize=9)
    ax.set_ylabel('final success, aggregate IQM (95% CI)', fontsize=9)
    ax.set_title(f'{b["tier"]} tier: success against cost', fontsize=10,
                 loc='left')
    ax.grid(alpha=0.3, which='both')
    ax.legend(fontsize=8, frameon=False, loc='lower right')
  fig.tight_layout()
  plots.save(fig, path)
  return True

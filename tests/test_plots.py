"""The report's figures read at a glance: success held to [0, 1], one colour
per method in every figure, one legend, and a figure that stays compact."""

import numpy as np
from PIL import Image

from launch.scoring import plots

from launch.scoring import selection_plot

METHODS = ('ppo', 'apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75', 'apgt_a1', 'ptf',
           'finetune', 'kickstart', 'source_policy', 'distill')
TARGETS = tuple(f'{d}/{g}' for d in ('reacher3', 'reacher4', 'insert3',
                                     'insert4') for g in ('g', 'g_prime'))


def _curves(targets, methods, runs=4, episodes=100, success=None):
  rng = np.random.default_rng(0)
  out = {}
  for t in targets:
    out[t] = {}
    for m in methods:
      s = (rng.uniform(0, 1, (runs, episodes)) > 0.5).astype(float)
      out[t][m] = (rng.normal(size=(runs, episodes)),
                   s if success is None else np.full((runs, episodes),
                                                     success))
  return out


def test_a_success_band_is_held_to_zero_and_one():
  data = np.array([[0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]])
  mean, low, high = plots.band(data)
  unclipped = mean - 1.96 * data.std(0) / np.sqrt(2)
  assert unclipped.min() < 0  # The raw interval runs past 0 ...
  mean, low, high = plots.band(data, plots.SUCCESS_LIMITS)
  assert low.min() >= 0 and high.max() <= 1  # ... the drawn one does not.


def test_success_axes_are_zero_to_one_even_for_an_all_zero_curve():
  fig = plots.curves_figure(_curves(TARGETS[:1], ('ppo', 'ptf'), success=0.0))
  drawn = [ax for ax in fig.axes if ax.axison]
  assert drawn and all(ax.get_ylim() == (0.0, 1.0) for ax in drawn)
  plots.pyplot().close(fig)
  # Reward: the bands' range with a 5% margin (hand-worked: [-1, 3]).
  bands = [(None, np.array([-1.0, 0.0]), np.array([1.0, 3.0]))]
  assert plots.curve_limits('reward', bands) == (-1.2, 3.2)


def test_a_method_has_one_colour_everywhere():
  assert plots.method_color('ppo') == plots.method_color('ppo [mine]') \
      == 'black'
  assert plots.method_color('apgt_a0.25') == \
      plots.method_color('apgt_a0.25 [reacher3]')
  shipped = {plots.method_color(m) for m in METHODS}
  assert len(shipped) == len(METHODS)  # Ten methods, ten colours.
  # A plug-in's colour is its name's, the same in every process.
  assert plots.method_color('mine') == plots.method_color('mine (yours)')
  # The curves' panel titles wear the method's colour.
  fig = plots.curves_figure(_curves(TARGETS[:2], METHODS))
  titles = {ax.get_title(): ax.title.get_color() for ax in fig.axes
            if ax.get_title()}
  assert titles['apgt_a0.25'] == plots.method_color('apgt_a0.25')
  assert len(fig.legends) == 1  # One legend for the figure, not per panel.
  assert all(ax.get_legend() is None for ax in fig.axes)
  plots.pyplot().close(fig)


def test_an_eight_target_figure_stays_compact(tmp_path):
  path = str(tmp_path / 'curves.png')
  plots.plot_curves(_curves(TARGETS, METHODS), path)
  for p in (path, plots.reward_path(path)):
    width, height = Image.open(p).size
    assert width <= 1300 and height <= 1000, (p, width, height)
  # Eight targets of one method against PPO: the targets run across.
  fig = plots.curves_figure(_curves(TARGETS, ('ppo', 'mine')))
  rows = {round(ax.get_position().y0, 3) for ax in fig.axes if ax.axison}
  assert len(rows) == 1
  plots.pyplot().close(fig)


def test_selection_shares_are_drawn_on_zero_to_one(tmp_path):
  shares = np.full((50, 4), 0.25)
  selection = {(t, m): (['G1', 'G2', 'G3', 'G4'], shares)
               for t in TARGETS[:2] for m in ('apgt_a0.5', 'ptf')}
  fig = selection_plot.selection_figure(selection)
  drawn = [ax for ax in fig.axes if ax.axison]
  assert len(drawn) == 4 and all(ax.get_ylim() == (0, 1) for ax in drawn)
  plots.pyplot().close(fig)
  selection_plot.plot_selection(selection, str(tmp_path / 'selection.png'))
  assert (tmp_path / 'selection.png').exists()


def test_equal_shares_are_dashed_in_turn_and_the_title_names_the_methods():
  equal = np.full((50, 4), 0.25)
  apart = np.tile([0.7, 0.1, 0.1, 0.1], (50, 1)) + np.linspace(
      0, 0.05, 4)[None]
  selection = {('reacher3/g', 'ptf'): (['G1', 'G2', 'G3', 'G4'], equal),
               ('reacher3/g', 'mine:Pick'): (['G1', 'G2', 'G3', 'G4'], apart)}
  fig = selection_plot.selection_figure(selection)
  assert fig._suptitle.get_text() == (  # pylint: disable=protected-access
      "Each source's share of the selections (PTF's option choices, "
      "mine:Pick's choices)")
  by_panel = [ax.get_lines() for ax in fig.axes if ax.get_lines()]
  styles = [{line.get_linestyle() for line in lines} for lines in by_panel]
  # The panel of equal shares is dashed, each curve at its own offset (so
  # every colour shows); the one whose curves lie apart is solid.
  assert {'-'} in styles and any(s != {'-'} for s in styles)
  dashed = next(lines for lines in by_panel
                if lines[0].get_linestyle() != '-')
  offsets = {line._dash_pattern[0] for line in dashed}  # pylint: disable=protected-access
  assert len(offsets) == 4
  plots.pyplot().close(fig)
  assert not selection_plot.overlapping(apart.T)
  assert selection_plot.overlapping(equal.T)


def test_the_task_picture_draws_the_suites_own_goals(tmp_path):
  # The README's picture: the goal map from the suite's constants, beside
  # the frames given (stand-ins here: rendering has its own tests).
  from hetero_suite import goal_map  # pylint: disable=import-outside-toplevel
  fig, ax = plots.pyplot().subplots()
  goal_map.draw_goal_map(ax)
  labels = {t.get_text() for t in ax.texts}
  assert {'G2', 'G3', 'G4', "g'"} <= labels and 'G1\n= g' in labels
  plots.pyplot().close(fig)
  path = str(tmp_path / 'tasks.png')
  goal_map.draw(path, [('a source', np.zeros((30, 30, 3))),
                       ('a target', np.ones((30, 30, 3)))])
  width, height = Image.open(path).size
  assert 800 <= width <= 1300 and height < 400

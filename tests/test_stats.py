"""IQM and bootstrap intervals against hand-worked numbers."""

import numpy as np
import pytest

from launch import stats


def test_iqm_hand_worked():
  # Sorted: -50 0 | 1 3 4 5 | 6 100; the middle four average 3.25.
  assert stats.iqm([0, 1, 3, 4, 5, 6, 100, -50]) == pytest.approx(3.25)
  assert stats.iqm([2.0]) == 2.0


def test_bootstrap_interval_covers_and_is_deterministic():
  scores = np.linspace(0, 1, 20)
  lo, hi = stats.stratified_bootstrap_ci(scores)
  assert lo < stats.iqm(scores) < hi
  assert (lo, hi) == stats.stratified_bootstrap_ci(scores)
  assert stats.stratified_bootstrap_ci(np.ones(5)) == (1.0, 1.0)


def test_stratified_resampling_stays_within_tasks():
  # Task 0 scores all 0, task 1 all 1: any within-task resample has IQM 0.5.
  scores = np.stack([np.zeros(6), np.ones(6)], axis=1)
  assert stats.stratified_bootstrap_ci(scores) == (0.5, 0.5)

"""Potential-based reward shaping from a source critic (Ng et al. 1999)."""

from agents.shaping.agent import Shaping
from agents.shaping.agent import ShapingOptions

__all__ = ['Shaping', 'ShapingOptions']

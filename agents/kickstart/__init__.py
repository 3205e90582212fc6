"""Kickstarting toward the best-matching source, with a decaying weight."""

from agents.kickstart.agent import Kickstart
from agents.kickstart.agent import KickstartOptions

__all__ = ['Kickstart', 'KickstartOptions']

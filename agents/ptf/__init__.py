"""PTF, the option-learning transfer baseline (issue #7)."""

from agents.ptf.agent import PTF
from agents.ptf.agent import PTFOptions

__all__ = ['PTF', 'PTFOptions']

"""PTF, the option-learning transfer baseline."""

from agents.ptf.agent import PTF
from agents.ptf.agent import PTFOptions

__all__ = ['PTF', 'PTFOptions']

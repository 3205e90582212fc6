"""The paper's adaptive policy-gradient transfer agent."""

from agents.apgt.agent import APGT
from agents.apgt.agent import APGTOptions

__all__ = ['APGT', 'APGTOptions']

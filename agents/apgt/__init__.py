"""The paper's adaptive policy-gradient transfer agent (issue #6)."""

from agents.apgt.agent import APGT
from agents.apgt.agent import APGTOptions

__all__ = ['APGT', 'APGTOptions']

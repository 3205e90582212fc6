"""Zero-shot transfer: the selected source's policy, with no learning."""

from agents.source_policy.agent import SourcePolicy
from agents.source_policy.agent import SourcePolicyOptions

__all__ = ['SourcePolicy', 'SourcePolicyOptions']

"""PPO plus policy distillation from the selected source, at a fixed weight."""

from agents.distill.agent import Distill
from agents.distill.agent import DistillOptions

__all__ = ['Distill', 'DistillOptions']

"""Fine-tuning from one source by weight surgery, then plain PPO."""

from agents.finetune.agent import Finetune
from agents.finetune.agent import FinetuneOptions

__all__ = ['Finetune', 'FinetuneOptions']

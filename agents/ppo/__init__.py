"""PPO, the paper's base learner (Sec. IV-A, Table II)."""

from agents.ppo.agent import PPO
from agents.ppo.config import PPOConfig

__all__ = ['PPO', 'PPOConfig']

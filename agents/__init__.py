"""Agents for hetero-suite (PPO, the adaptive transfer agent and PTF).

Not implemented yet: the agent interface and PPO are issue #4, the adaptive
policy-gradient transfer agent issue #6, PTF issue #7.
"""

"""Morphology-agnostic modular policies: one network for an arm of any length.

`links` reads an arm's links from its state names; `smp` is SMP's shared
module with bottom-up and top-down messages, `transformer` an encoder over
the link tokens; `pretrain` distils the shipped source models into one
such network (route (a)), or trains it by PPO on the sources' tasks
(route (b)); `agent` holds the zero-shot and fine-tuned methods. PPO
trains them through `PPOConfig.architecture` (`agents.architectures`).
"""

"""Integrations for agents advice-gym did not write: they learn from a GuidedEnv correctly.

* `adapters.agents.sb3`: Stable-Baselines3's off-policy algorithms (TD3, SAC, DDPG).
"""

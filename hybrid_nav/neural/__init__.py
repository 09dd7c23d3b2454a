"""Learners (place-cell actor-critic, SARSA, CACLA, SAC + HER, ...). torch is imported only here.

The contract every learner follows is :class:`hybrid_nav.neural.base.Learner`; learners are
found by name through ``hybrid_nav.registry.registry("learner")`` without importing them.
"""

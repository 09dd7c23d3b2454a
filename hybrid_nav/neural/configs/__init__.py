"""The learners' config models, one torch-free module per learner (``neural/configs/NAME.py``).

Listing and documenting the learners (``hybrid-nav learners --markdown``) reads these without
importing torch. :data:`LEARNER_CONFIGS` names each built-in learner's config by entry point
``"module:Class"`` (the form a registry :class:`~hybrid_nav.registry.Spec`'s ``params`` takes).
"""

from __future__ import annotations

from hybrid_nav.config import Config
from hybrid_nav.registry import load_entry_point

LEARNER_CONFIGS: dict[str, str] = {
    "actor_critic": "hybrid_nav.neural.configs.actor_critic:ActorCriticConfig",
    "cacla": "hybrid_nav.neural.configs.cacla:CaclaConfig",
    "gaussian_ac": "hybrid_nav.neural.configs.gaussian_ac:GaussianACConfig",
    "homing": "hybrid_nav.neural.configs.homing:HomingLearnerConfig",
    "mac": "hybrid_nav.neural.configs.mac:MacConfig",
    "sac_her": "hybrid_nav.neural.configs.sac_her:SacHerConfig",
    "sarsa": "hybrid_nav.neural.configs.sarsa:SarsaConfig",
}
"""Built-in learner name -> its config class's entry point."""


def learner_config(name: str) -> type[Config] | None:
    """The config class of built-in learner ``name`` (imported without torch), or None."""
    entry = LEARNER_CONFIGS.get(name)
    return None if entry is None else load_entry_point(entry, f"learner '{name}' config")

"""hybrid_nav: hybrid behaviour orchestration (py_trees + learned and classical controllers).

Importing the package registers its Gymnasium tasks (``hybrid_nav/Approach-v0``, ``Dock-v0``,
``Reach-v0``, ``Grasp-v0``).
"""

__version__ = "0.1.0"

from hybrid_nav.tasks import register_envs as _register_envs  # noqa: E402

_register_envs()

_API = ("load_scenario", "run", "make_env")


def __getattr__(name: str) -> object:
    """The Python API (:mod:`hybrid_nav.api`), imported on first use."""
    if name in _API:
        from hybrid_nav import api

        return getattr(api, name)
    raise AttributeError(f"module 'hybrid_nav' has no attribute {name!r}")

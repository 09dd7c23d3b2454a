"""hybrid_nav: hybrid behaviour orchestration (py_trees + learned and classical controllers).

Importing the package registers its Gymnasium tasks (``hybrid_nav/Approach-v0``, ``Dock-v0``,
``Reach-v0``, ``Grasp-v0``).
"""

__version__ = "0.1.0"

from hybrid_nav.tasks import register_envs as _register_envs  # noqa: E402

_register_envs()

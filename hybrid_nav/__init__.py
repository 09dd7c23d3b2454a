"""hybrid_nav: hybrid behaviour orchestration (py_trees + learned/classical controllers) in PyBullet."""

__version__ = "0.1.0"

"""An example hybrid_nav plugin (see ``README.md``).

Installed, its entry points (``pyproject.toml``) make every entry available by name. Without
installing, name the modules as plugins: ``--plugin hn_example`` imports the behaviour, the
controller and the learner (this module), ``--plugin hn_example.success`` the success condition.
"""

from hn_example import behaviours, controllers, learner  # noqa: F401  (their decorators register)

"""Importing this module registers the built-in controllers."""

import hybrid_nav.controllers.ik_grasp  # noqa: F401
import hybrid_nav.controllers.scripted  # noqa: F401

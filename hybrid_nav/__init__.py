"""hybrid_nav: hybrid behaviour orchestration (py_trees + learned and classical controllers).

Importing the package registers its Gymnasium tasks (``hybrid_nav/Approach-v0``, ``Dock-v0``,
``Reach-v0``, ``Grasp-v0``, ...) and nothing heavier: the public API below is imported on first
use (a module ``__getattr__``), so ``import hybrid_nav`` costs no torch, OMPL or PyBullet.

Extending the framework (in a plugin: a module or file a scenario's ``plugins:`` or ``--plugin``
names, or an installed distribution's entry points)::

    import hybrid_nav

    @hybrid_nav.behaviour("say")                  # a py_trees behaviour, typed kwargs = params
    class Say(py_trees.behaviour.Behaviour): ...

    @hybrid_nav.controller("dock", "careful")     # a controller of a phase
    class Careful(hybrid_nav.Controller):
        inner = hybrid_nav.make_controller("dock", "scripted", max_v=0.1)  # wrap another

    @hybrid_nav.learner("tiny", tasks=["pointmass"])   # a learner for ``hybrid-nav train``
    class Tiny(Learner): ...

    @hybrid_nav.success_condition("near_home")    # a scenario's ``success:`` rule
    def near_home(...): ...
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

from hybrid_nav.tasks import register_envs as _register_envs  # noqa: E402

_register_envs()

_LAZY: dict[str, str] = {
    # decorators that register extension points
    "behaviour": "hybrid_nav.behaviours.registry:behaviour",
    "controller": "hybrid_nav.controllers.base:controller",
    "learner": "hybrid_nav.neural.base:learner",
    "success_condition": "hybrid_nav.success:success_condition",
    # controllers, so that one can wrap another
    "Controller": "hybrid_nav.controllers.base:Controller",
    "ControllerParams": "hybrid_nav.controllers.params:ControllerParams",
    "ControlContext": "hybrid_nav.controllers.base:ControlContext",
    "make_controller": "hybrid_nav.controllers.base:make_controller",
    # behaviours and learners: the base classes a plugin's entries build on
    "BehaviourParams": "hybrid_nav.behaviours.registry:BehaviourParams",
    "Learner": "hybrid_nav.neural.base:Learner",
    "Config": "hybrid_nav.config:Config",
    # the registry itself
    "Spec": "hybrid_nav.registry:Spec",
    "RegistryError": "hybrid_nav.registry:RegistryError",
    "load_plugin": "hybrid_nav.plugins:load_plugin",
    # the Python API (hybrid_nav.api): load_scenario, run(..., on_tick=...), make_env
    "load_scenario": "hybrid_nav.api:load_scenario",
    "run": "hybrid_nav.api:run",
    "make_env": "hybrid_nav.api:make_env",
}
"""Public name -> ``"module:attr"``, imported on first access."""

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    entry = _LAZY.get(name)
    if entry is None:
        raise AttributeError(f"module 'hybrid_nav' has no attribute '{name}'")
    import importlib

    module, _, attr = entry.partition(":")
    try:
        value = getattr(importlib.import_module(module), attr)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise
        raise AttributeError(
            f"hybrid_nav.{name} is not available in this version ({module} is missing)"
        ) from None
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})

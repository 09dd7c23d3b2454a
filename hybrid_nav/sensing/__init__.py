"""The sensing layer: what controllers, learners, behaviours and tasks share below them.

Its data (:mod:`hybrid_nav.readings`, the facade of :mod:`hybrid_nav.sealed` and
:mod:`hybrid_nav.sensing.geometry`) sits below the simulator, which fills it in; the rest sits
above ``sim/``, ``perception/`` and ``planning/``:

- :mod:`hybrid_nav.sensing.geometry`: the robot's dimensions, motion limits and stowed arm, in
  one place;
- :mod:`hybrid_nav.sensing.sensors`: the camera senses of a navigation step (``NavSensors``,
  ``PanTiltSensors``), the only module here that renders through the simulator;
- :mod:`hybrid_nav.sensing.observations`: the approach, dock and pan/tilt observation encoders;
- :mod:`hybrid_nav.sensing.phases`: each phase's encoding, bounds and sensed reward
  (``PhaseSpec``), shared by the tasks and the tree;
- :mod:`hybrid_nav.sensing.faces`: the table's face fitted to the range rays;
- :mod:`hybrid_nav.sensing.homing`: the visual homing observation (strip histograms);
- :mod:`hybrid_nav.sensing.grasp` and :mod:`hybrid_nav.sensing.grasp_stage`: the wrist
  camera's look before a grasp and the tree side of a grasper in Grasp-v0's terms (inverse
  kinematics: pinocchio and OMPL);
- :mod:`hybrid_nav.sensing.reflexes`: the reactive layers and fixed manoeuvres shared by the
  scripted and learned controllers (dead reckoning, Braitenberg avoidance, the escape, the
  stall back-off, the sidesteps).

Listing and validating a scenario import only the light ones (no PyBullet, torch, pinocchio or
OMPL; ``tests/test_layers.py`` checks it). mypy checks the layer strictly (``pyproject.toml``).
"""

"""The sensing layer: what controllers, learners and behaviours share below them.

It imports no simulator (PyBullet), no torch and no OMPL, so listing and validating a scenario
(which builds learners to check their checkpoints) stays light:

- :mod:`hybrid_nav.sensing.geometry`: the robot's dimensions and motion limits, in one place;
- :mod:`hybrid_nav.sensing.reflexes`: the reactive layers shared by the scripted and the learned
  approach controllers (dead reckoning, Braitenberg avoidance, the escape, the stall back-off);
- :mod:`hybrid_nav.sensing.faces`: the table's face fitted to the range rays.
"""

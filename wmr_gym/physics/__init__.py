"""The robot in pymunk: one robot (``RobotPhysics``) or a batch in one Space (``BatchRobotPhysics``), driven by
wheel torques, with the wheels' lateral grip as friction-limited constraints. ``_chipmunk`` is the private
adapter below pymunk's public API that the batch uses."""

from wmr_gym.physics.robot import BatchRobotPhysics, Plant, RobotPhysics, TractionModel

__all__ = ["BatchRobotPhysics", "Plant", "RobotPhysics", "TractionModel"]

"""The value types the built-in skills bring (entry-point group ``adl_exec.value_types``).

Registered under the name ``skills`` in pyproject.toml; the core's generic types (``Pose``,
``JointConfig``, numbers, ...) live in adl_exec/values.py.  Kept free of heavy imports: the
executive reads this mapping while it checks skills' parameter types.
"""

from __future__ import annotations

VALUE_TYPES: dict[str, str] = {
    "Trajectory": "a time-parameterised joint trajectory (skills.motion.types.Trajectory)",
    "HandleEstimate": "a perceived door handle (skills.perception.types.HandleEstimate)",
    "DoorEstimate": "a perceived door plane and hinge (skills.perception.types.DoorEstimate)",
    "Grasp": "a grasp: pre-grasp, grasp and post-grasp poses with their joint solutions",
    "Constraints": "task constraints on a motion (skills.motion.constraints.Constraints)",
    "SpoonEstimate": "a perceived spoon (skills.perception.types.SpoonEstimate)",
    "BowlEstimate": "a perceived bowl (skills.perception.types.BowlEstimate)",
    "ObjectPose": "a perceived known object's pose (skills.perception.types.ObjectPose)",
    "MouthEstimate": "a perceived mouth target of the user (skills.perception.types.MouthEstimate)",
    "FoodCheck": "what the camera saw on the spoon (skills.perception.types.FoodCheck)",
    "SweptMotion": "a planned sweep of the hand about a line: a lever turn or a door pull "
                   "(skills.motion.values.SweptMotion)",
    "HeldObject": "an object held in the gripper and its pose in the hand "
                  "(skills.motion.values.HeldObject)",
}

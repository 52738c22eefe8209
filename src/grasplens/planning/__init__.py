"""Power-grasp planning on incomplete point clouds (seed 002).

Candidate points scored by task and by the LS-SVM curvature model, the palm aligned with the
surface normal, a 7-DOF arm's inverse kinematics and Yoshikawa manipulability.

The arm: :mod:`~grasplens.planning.arm` (a Franka Panda from its DH parameters with the
three-finger hand on its flange, beside the table), :mod:`~grasplens.planning.kinematics`
(forward kinematics, MuJoCo Jacobians, manipulability, table contacts, hand orientations about a
normal), :mod:`~grasplens.planning.ik` (damped-least-squares IK and the best configuration).
"""

from grasplens.planning.arm import DEFAULT_BASE_POSE, ArmModel, build_arm
from grasplens.planning.ik import (
    ArmConfiguration,
    ConfigurationChoice,
    IKOptions,
    IKResult,
    best_configuration,
    solve_ik,
)
from grasplens.planning.kinematics import (
    PlanningError,
    manipulability,
    orientations,
    table_contacts,
    tcp_jacobian,
    tcp_pose,
)

__all__ = [
    "DEFAULT_BASE_POSE",
    "ArmConfiguration",
    "ArmModel",
    "ConfigurationChoice",
    "IKOptions",
    "IKResult",
    "PlanningError",
    "best_configuration",
    "build_arm",
    "manipulability",
    "orientations",
    "solve_ik",
    "table_contacts",
    "tcp_jacobian",
    "tcp_pose",
]

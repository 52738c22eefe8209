"""Power-grasp planning on incomplete point clouds (seed 002).

Candidate points scored by task and by the LS-SVM curvature model, the palm aligned with the
surface normal, a 7-DOF arm's inverse kinematics and Yoshikawa manipulability.

The arm: :mod:`~grasplens.planning.arm` (a Franka Panda from its DH parameters with the
three-finger hand on its flange, beside the table), :mod:`~grasplens.planning.kinematics`
(forward kinematics, MuJoCo Jacobians, manipulability, table contacts, hand orientations about a
normal), :mod:`~grasplens.planning.ik` (damped-least-squares IK and the best configuration).
The planner: :mod:`~grasplens.planning.candidates` (candidate points and their score
s = w1 t + w2 v), :mod:`~grasplens.planning.pipeline` (``plan_grasp``: cloud -> size, regions,
candidates, hand pose and joints; ``simulated_cloud``).
Execution and learning: :mod:`~grasplens.planning.execution` (a power grasp planned for one
candidate and executed in the simulator, with the seed's success measure) and
:mod:`~grasplens.planning.session` (the seed's learning protocol; import it from its module).
"""

from grasplens.planning.arm import DEFAULT_BASE_POSE, ArmModel, build_arm
from grasplens.planning.candidates import Candidates, ScoreWeights, score_candidates
from grasplens.planning.execution import (
    ExecutionResult,
    PowerGraspPose,
    execute_grasp,
    plan_power_grasp,
)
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
from grasplens.planning.pipeline import GraspPlan, hand_span, plan_grasp, simulated_cloud

__all__ = [
    "DEFAULT_BASE_POSE",
    "ArmConfiguration",
    "ArmModel",
    "Candidates",
    "ConfigurationChoice",
    "ExecutionResult",
    "GraspPlan",
    "IKOptions",
    "IKResult",
    "PlanningError",
    "PowerGraspPose",
    "ScoreWeights",
    "best_configuration",
    "build_arm",
    "execute_grasp",
    "hand_span",
    "manipulability",
    "orientations",
    "plan_grasp",
    "plan_power_grasp",
    "score_candidates",
    "simulated_cloud",
    "solve_ik",
    "table_contacts",
    "tcp_jacobian",
    "tcp_pose",
]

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

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "DEFAULT_BASE_POSE": "grasplens.planning.arm",
    "ArmConfiguration": "grasplens.planning.ik",
    "ArmModel": "grasplens.planning.arm",
    "Candidates": "grasplens.planning.candidates",
    "ConfigurationChoice": "grasplens.planning.ik",
    "ExecutionResult": "grasplens.planning.execution",
    "GraspPlan": "grasplens.planning.pipeline",
    "IKOptions": "grasplens.planning.ik",
    "IKResult": "grasplens.planning.ik",
    "PlanningError": "grasplens.planning.kinematics",
    "PowerGraspPose": "grasplens.planning.execution",
    "ScoreWeights": "grasplens.planning.candidates",
    "best_configuration": "grasplens.planning.ik",
    "build_arm": "grasplens.planning.arm",
    "execute_grasp": "grasplens.planning.execution",
    "hand_span": "grasplens.planning.pipeline",
    "manipulability": "grasplens.planning.kinematics",
    "orientations": "grasplens.planning.kinematics",
    "plan_grasp": "grasplens.planning.pipeline",
    "plan_power_grasp": "grasplens.planning.execution",
    "score_candidates": "grasplens.planning.candidates",
    "simulated_cloud": "grasplens.planning.pipeline",
    "solve_ik": "grasplens.planning.ik",
    "table_contacts": "grasplens.planning.kinematics",
    "tcp_jacobian": "grasplens.planning.kinematics",
    "tcp_pose": "grasplens.planning.kinematics",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})

"""The root error of grasplens and its families.

Every error the library raises on purpose derives from :class:`GraspLensError`, so a caller can
catch one type. Messages name the offending value, what was expected and, where possible, the fix.
"""

from __future__ import annotations

__all__ = [
    "AnalysisError",
    "AnnotationError",
    "ConfigError",
    "DatabaseError",
    "ExplainError",
    "GeometryError",
    "GraspLensError",
    "GraspLensWarning",
    "GripperError",
    "IncompleteDatabaseWarning",
    "LearnError",
    "MassGuessWarning",
    "MeshError",
    "PerceptionError",
    "PlanningError",
    "QualityError",
    "ReportError",
    "SimulationError",
]


class GraspLensError(Exception):
    """Root of every error grasplens raises on purpose."""


class GeometryError(GraspLensError, ValueError):
    """A pose or rotation value is invalid (wrong shape, not finite, zero quaternion)."""


class MeshError(GraspLensError):
    """An object mesh cannot be loaded, repaired or used."""


class GripperError(GraspLensError):
    """A gripper model or one of its settings is invalid."""


class ConfigError(GraspLensError):
    """A configuration value (context, option, size syntax) is invalid."""


class DatabaseError(GraspLensError):
    """A grasp database cannot be written, resumed or read."""


class SimulationError(GraspLensError):
    """A scene cannot be built or compiled (trial-level failures are outcomes, not errors)."""


class AnalysisError(GraspLensError, ValueError):
    """Counts, contexts or a trials table given to an analysis are invalid."""


class QualityError(GraspLensError, ValueError):
    """Contact arrays or parameters given to a quality metric are invalid (shape, values)."""


class ReportError(GraspLensError):
    """A report cannot be built from the given databases or figures."""


class AnnotationError(GraspLensError, ValueError):
    """An image annotation file (contacts, contour or mask) cannot be read or is invalid."""


class LearnError(GraspLensError, ValueError):
    """A training table, model name or saved model is invalid."""


class ExplainError(GraspLensError, ValueError):
    """An explanation cannot be made (e.g. no example with the opposite prediction)."""


class PerceptionError(GraspLensError, ValueError):
    """A point cloud (file or array), depth image, stereo pair or perception parameter is
    invalid."""


class PlanningError(GraspLensError, ValueError):
    """An input to grasp planning is invalid (a Jacobian's shape, a normal, a count, an option)."""


class GraspLensWarning(UserWarning):
    """Root of every warning grasplens gives: something was adjusted or looks wrong, and the
    work went on (the CLI prints each as one ``warning:`` line)."""


class IncompleteDatabaseWarning(GraspLensWarning):
    """A grasp database holds fewer trials than its run planned (the run was stopped early);
    what it holds is read, and rerunning the same command with the same --out finishes it."""


class MassGuessWarning(GraspLensWarning):
    """An object's mass is a guess, density x volume: its file gives no mass and no --mass was
    passed (``ObjectModel.mass_source == "density"``); the run goes on with the guess."""

"""The error family of the report package.

Lives here because only ``grasplens.report`` raises it; it belongs in :mod:`grasplens.errors`
beside the other families and can move there without changing callers that catch
:class:`~grasplens.errors.GraspLensError`.
"""

from __future__ import annotations

from grasplens.errors import GraspLensError

__all__ = ["ReportError"]


class ReportError(GraspLensError):
    """A figure or report cannot be made from the given data, or cannot be written."""

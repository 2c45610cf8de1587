"""The course-keeping kind of trial (registered on import)."""

from ..registry import register
from .kind import COURSE, CourseKind

__all__ = ["COURSE", "CourseKind"]

register(COURSE)

"""Named coordinate frames: tool frames (flange -> TCP) and user frames
(user -> base), and pose conversions between the base and a user frame.

Names follow the ``a2b`` habit: ``user2base`` maps coordinates given in the
user frame into the base frame. Poses are (x, y, z mm, a, b, c deg) in the
robot's Euler convention.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from er50hmi.kinematics.orientation import matrix_to_pose, pose_to_matrix


def invert(t: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """Inverse of a rigid 4x4 (or 3x4) transform."""
    a = np.asarray(t, dtype=float)
    out = np.eye(4)
    r = a[:3, :3]
    out[:3, :3] = r.T
    out[:3, 3] = -r.T @ a[:3, 3]
    return out


@dataclass(frozen=True)
class Frame:
    """A named rigid transform given as a pose; ``kind`` is "tool" or "user"."""

    name: str
    kind: str
    pose: tuple[float, float, float, float, float, float]
    convention: str = "zyz"

    def __post_init__(self) -> None:
        if self.kind not in ("tool", "user", "base"):
            raise ValueError(f"frame {self.name!r}: kind must be tool, user or base, "
                             f"not {self.kind!r}")
        if len(self.pose) != 6:
            raise ValueError(f"frame {self.name!r}: pose needs 6 values, got {len(self.pose)}")

    @property
    def matrix(self) -> np.ndarray:
        """tool: flange->TCP (``tool2flange``); user: ``user2base``."""
        return pose_to_matrix(self.pose, self.convention)


BASE = Frame("base", "base", (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))


def base_from_user(t_user: np.ndarray, user: Frame) -> np.ndarray:
    """A transform expressed in ``user`` re-expressed in the base frame."""
    return user.matrix @ t_user


def user_from_base(t_base: np.ndarray, user: Frame) -> np.ndarray:
    return invert(user.matrix) @ t_base


def pose_in_user(pose_base: Sequence[float], user: Frame, convention: str = "zyz"
                 ) -> tuple[float, ...]:
    """A base-frame pose expressed in the user frame."""
    return matrix_to_pose(user_from_base(pose_to_matrix(pose_base, convention), user), convention)


def pose_in_base(pose_user: Sequence[float], user: Frame, convention: str = "zyz"
                 ) -> tuple[float, ...]:
    """A user-frame pose expressed in the base frame."""
    return matrix_to_pose(base_from_user(pose_to_matrix(pose_user, convention), user), convention)

"""Affine map between the paper's joint-angle convention and a robot model's joint coordinates.

``q_model = sign * q_paper + offset`` and ``qdot_model = sign * qdot_paper``, per joint, in the
order of ``core.JOINT_NAMES``. The quadruped in ``models/`` defines its own map (see
``drake_gait.model``); this module knows nothing about Drake.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .core.params import JOINT_NAMES


def _ones() -> np.ndarray:
    return np.ones(len(JOINT_NAMES))


def _zeros() -> np.ndarray:
    return np.zeros(len(JOINT_NAMES))


@dataclass(frozen=True)
class JointMap:
    sign: np.ndarray = field(default_factory=_ones)  # (12,) each +1 or -1
    offset: np.ndarray = field(default_factory=_zeros)  # (12,) rad

    def __post_init__(self) -> None:
        sign = np.asarray(self.sign, dtype=float)
        offset = np.asarray(self.offset, dtype=float)
        if sign.shape != (12,) or not np.all(np.abs(sign) == 1.0):
            raise ValueError(f"JointMap.sign = {sign!r} must be 12 entries of +1 or -1")
        if offset.shape != (12,) or not np.all(np.isfinite(offset)):
            raise ValueError(f"JointMap.offset = {offset!r} must be 12 finite angles (rad)")
        object.__setattr__(self, "sign", sign)
        object.__setattr__(self, "offset", offset)

    def to_model(self, q_paper, qdot_paper=None):
        q = self.sign * np.asarray(q_paper) + self.offset
        return q if qdot_paper is None else (q, self.sign * np.asarray(qdot_paper))

    def to_paper(self, q_model, qdot_model=None):
        q = self.sign * (np.asarray(q_model) - self.offset)
        return q if qdot_model is None else (q, self.sign * np.asarray(qdot_model))

    def desired_state(self, q_paper, qdot_paper) -> np.ndarray:
        """``[q_model; qdot_model]`` (24,), the layout of a plant's desired-state input."""
        q, qd = self.to_model(q_paper, qdot_paper)
        return np.concatenate([q, qd], axis=-1)

    def affine(self) -> tuple[np.ndarray, np.ndarray]:
        """``(D, y0)`` with desired_state = D @ [q; qdot] + y0, for a C++ AffineSystem."""
        d = np.diag(np.concatenate([self.sign, self.sign]))
        return d, np.concatenate([self.offset, np.zeros(12)])


IDENTITY = JointMap()

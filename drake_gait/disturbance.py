"""A horizontal push on the trunk: the robustness tests' disturbance (a scenario's ``push`` key).

:class:`TrunkPush` outputs one ``ExternallyAppliedSpatialForce`` on the trunk's origin, constant over
``[start, start + duration)`` and zero elsewhere, for the plant's ``applied_spatial_force`` input.
The force is in the world frame: ``force_x`` forward, ``force_y`` to the left (N); on the planar base
only ``force_x`` acts (the lateral component meets the base's constraint).

(No ``from __future__ import annotations``: pydrake's ``yaml_load_typed`` reads PushConfig's field
types, which must be real types.)
"""


import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


@dataclass
class PushConfig:
    """A push on the trunk (world frame, N, s); ``start`` null: no push."""

    #: when the push begins, s (null: no push)
    start: float | None = None
    #: how long it lasts, s
    duration: float = 0.2
    #: forward force, N (negative: backward)
    force_x: float = 0.0
    #: leftward force, N (free base only)
    force_y: float = 0.0

    def validate(self) -> None:
        """Raise ValueError naming the field, its value and the rule."""
        if self.start is not None and not (math.isfinite(self.start) and self.start >= 0.0):
            raise ValueError(f"key 'push.start' = {self.start!r} must be a time >= 0 s (or null: no push)")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"key 'push.duration' = {self.duration!r} must be > 0 s")
        for name in ("force_x", "force_y"):
            value = getattr(self, name)
            if not math.isfinite(value) or abs(value) > 1e4:
                raise ValueError(f"key 'push.{name}' = {value!r} must be a finite force within +-1e4 N")

    @property
    def active(self) -> bool:
        return self.start is not None and (self.force_x != 0.0 or self.force_y != 0.0)


class TrunkPush(LeafSystem):
    """Output ``spatial_forces``: a list of one ExternallyAppliedSpatialForce on ``body`` (its origin),
    ``(force_x, force_y, 0)`` in the world frame during ``[start, start + duration)``, else zero."""

    def __init__(self, body, push: PushConfig):
        super().__init__()
        push.validate()
        self._index = body.index()
        self._push = push
        self.DeclareAbstractOutputPort("spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
                                       self._calc)

    def _calc(self, context, output) -> None:
        t = context.get_time()
        p = self._push
        on = p.start is not None and p.start <= t < p.start + p.duration
        f = ExternallyAppliedSpatialForce()
        f.body_index = self._index
        f.p_BoBq_B = np.zeros(3)
        f.F_Bq_W = SpatialForce(np.zeros(3), np.array([p.force_x, p.force_y, 0.0]) if on else np.zeros(3))
        output.set_value([f])

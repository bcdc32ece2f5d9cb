"""The closed loop's controller choice, in the scenario's ``controller`` key: a tagged union in Drake's style
(``pydrake.common.yaml``; drake/examples/hardware_sim's ``model_drivers``), one small dataclass per choice::

    controller: !PlantPd {kp: 15000, kd: 2500}          # eq 27's PD, implicit in SAP (the paper's; default)
    controller: !ExplicitPd {kp: 300, kd: 6}            # the same PD as a PidController block
    controller: !PitchBalance {kp: 0.5, kd: 0.05}       # trunk-pitch feedback on the references, then the plant PD
    controller: !StanceLayer {gains: {height: 0.44}}    # the stance layer (position mode), then the plant PD
    controller: !WholeBody {gains: {...}, joints: {...}, bands: [{start: 2.8, full: 3.2, gains: {...}}]}
    controller: !Stack {gains: {...}, retarget: {...}}  # retargeted references, MPC stance forces, joint PDs
    controller: !Stack3d {gains: {clearance: 0.06}}     # the 3-D stack (robot table3_3d, free base; issue 13)

Each is applied to the diagram by its own ``closed_loop._apply_<name>`` function. A dotted override
(``--set controller.kp=12000``, a campaign grid key, a ``drake-gait tune`` space) sets a field of the type
the file's tag names (the first, ``PlantPd``, when the file names none); the tag itself is changed by
setting the whole value, e.g. ``--set 'controller={_tag: "!WholeBody"}'`` (pydrake's own spelling of a tag
in a mapping).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads the field types.)
"""

from dataclasses import dataclass, field

from .balance import StanceBand, StanceGains, default_stance_bands
from .control.config3d import Stack3dGains
from .control.dynamic_plan import DynamicPlanConfig
from .control.receding import RecedingConfig
from .control.retarget import RetargetConfig
from .control.sagittal3d import FrontalGains
from .control.stack import StackGains
from .whole_body import WholeBodyBand, WholeBodyGains


@dataclass
class PlantPd:
    """Eq (27)'s PD on the generator's references as the plant's own implicit PD (``PdControllerGains``
    on the actuators, solved inside SAP): stable at the paper's gains at a 1 ms step."""

    #: N m/rad and N m s/rad
    kp: float = 15000.0
    kd: float = 2500.0

    def validate(self, where: str = "controller") -> None:
        _non_negative(self, ("kp", "kd"), where)


@dataclass
class ExplicitPd:
    """The PD as an explicit PidController block driving the actuation input (through the effort limits);
    explicit at the plant step, so ``kd * dt / I << 2`` (the paper's gains diverge here)."""

    kp: float = 300.0
    kd: float = 6.0

    def validate(self, where: str = "controller") -> None:
        _non_negative(self, ("kp", "kd"), where)


@dataclass
class PitchBalance:
    """Trunk-pitch feedback onto the shoulder and hip references (beyond the paper; planar base), then the
    plant PD ``pd``: ``kp`` rad of reference per rad of trunk pitch, ``kd`` per rad/s."""

    kp: float = 0.5
    kd: float = 0.05
    pd: PlantPd = field(default_factory=PlantPd)

    def validate(self, where: str = "controller") -> None:
        _non_negative(self, ("kp", "kd"), where)
        self.pd.validate(f"{where}.pd")


@dataclass
class StanceLayer:
    """The stance layer beyond the paper in position mode (:class:`drake_gait.balance.StanceLayer`; planar
    base): ground-consistent stance references under the plant PD ``pd``. ``gains`` hold below the speed
    bands; ``bands`` (at most one) the values the gains and the sweep move to with the commanded speed."""

    pd: PlantPd = field(default_factory=PlantPd)
    gains: StanceGains = field(default_factory=StanceGains)
    bands: list[StanceBand] = field(default_factory=default_stance_bands)

    def validate(self, where: str = "controller") -> None:
        self.pd.validate(f"{where}.pd")
        _validate_layer(self, where)


@dataclass
class WholeBody:
    """The stance layer's whole-body torque mode (:class:`drake_gait.whole_body.WholeBodyController`;
    planar base): per-phase joint impedances ``joints`` and the load split's foot forces as torques, the
    stride plan when ``joints.plan`` > 0. ``gains`` and ``bands`` as :class:`StanceLayer`'s; a band's
    ``joints`` are the joint-level values it moves to."""

    gains: StanceGains = field(default_factory=StanceGains)
    joints: WholeBodyGains = field(default_factory=WholeBodyGains)
    bands: list[WholeBodyBand] = field(default_factory=lambda: [WholeBodyBand(start=b.start, full=b.full, gains=b.gains)
                                                                for b in default_stance_bands()])

    def validate(self, where: str = "controller") -> None:
        _validate_layer(self, where)
        _renamed(self.joints.validate, f"{where}.joints")
        for i, band in enumerate(self.bands):
            joints = band.whole_body(self.joints)
            if joints is not None:
                _renamed(joints.validate, f"{where}.bands[{i}].joints")


@dataclass
class Stack:
    """The sagittal locomotion stack (:mod:`drake_gait.control.stack`; planar base): the generator's references
    retargeted to the ground (``retarget``), stance forces from a convex MPC along the retargeted body
    trajectory, joint PDs with gains from the robot's inertias (``gains``)."""

    gains: StackGains = field(default_factory=StackGains)
    #: the retargeting; its forward corner at 1 Hz (the trunk's forward speed changes only as fast as ground
    #: forces within friction make it: at the retargeting's own 3 Hz a 1.19 m/s walk asks 30 m/s^2), and the
    #: ground's limits on the trunk's acceleration (force_weight; without them a quarter of a trot's samples
    #: ask the ground to pull the trunk down, which no force plan can track; 0.1 rad per m/s^2: the rows hold
    #: within 0.5 m/s^2 and Gauss-Newton settles within its 80 iterations, at 1.0 it does not)
    retarget: RetargetConfig = field(default_factory=lambda: RetargetConfig(
        forward_corner_frequency=1.0, force_weight=0.1, iterations=80))
    #: the dynamic retargeting (:mod:`drake_gait.control.dynamic_plan`; ``enabled: true`` to use it, planar base):
    #: the plan above as the start of a trajectory optimisation of the whole robot, whose result the stack tracks
    dynamic_plan: DynamicPlanConfig = field(default_factory=DynamicPlanConfig)
    #: the dynamic plan re-solved from the measured state as the run goes (:mod:`drake_gait.control.receding`;
    #: ``enabled: true`` to use it, with the dynamic plan): its torques and a joint PD in place of the force plan's
    receding: RecedingConfig = field(default_factory=RecedingConfig)

    def validate(self, where: str = "controller") -> None:
        self.gains.validate(f"{where}.gains")
        self.retarget.validate(f"{where}.retarget")
        self.dynamic_plan.validate(f"{where}.dynamic_plan")
        self.receding.validate(f"{where}.receding")
        if self.receding.enabled and not self.dynamic_plan.enabled:
            raise ValueError(f"{where}.receding.enabled = True is invalid: the receding window re-solves the dynamic "
                             f"plan, so it needs {where}.dynamic_plan.enabled: true (Stack)")


@dataclass
class Stack3d:
    """The 3-D stack (:class:`drake_gait.control.stack3d.Stack3dController`; issue 13, beyond the paper): the
    generator's schedule and references through a centroidal convex MPC, stance torques ``-J^T f``, swing and
    ab/adduction from Raibert footholds, on the free-floating 3-D robot (scenario keys ``robot: table3_3d``,
    ``plant.base: free``; the scenario's ``yaw_rate`` and ``lateral_speed`` feed its command inputs)."""

    gains: Stack3dGains = field(default_factory=Stack3dGains)
    #: the planar stack on the 3-D robot instead (:mod:`drake_gait.control.sagittal3d`): the sagittal stack (its
    #: dynamic plan and receding window) on the 3-D state projected onto the sagittal plane drives the 12 sagittal
    #: joints, ``frontal`` the ab/adduction joints; ``gains`` is then not used. None: the centroidal stack above
    sagittal: Stack | None = None
    frontal: FrontalGains = field(default_factory=FrontalGains)

    def validate(self, where: str = "controller") -> None:
        self.gains.validate(f"{where}.gains")
        if self.sagittal is not None:
            self.sagittal.validate(f"{where}.sagittal")
        self.frontal.validate(f"{where}.frontal")


#: the controller choices (the scenario's ``controller`` tags); the first is the default
Controller = PlantPd | ExplicitPd | PitchBalance | StanceLayer | WholeBody | Stack | Stack3d


def _non_negative(config, names, where: str) -> None:
    for name in names:
        value = getattr(config, name)
        if not value >= 0.0:
            raise ValueError(f"{where}.{name} = {value!r} must be >= 0")


def _renamed(check, where: str) -> None:
    """Run ``check`` (a WholeBodyGains.validate) with its messages naming the key at ``where``."""
    try:
        check()
    except ValueError as exc:
        raise ValueError(str(exc).replace("WholeBodyGains.", f"{where}.")) from None


def _validate_layer(config, where: str) -> None:
    config.gains.validate(f"{where}.gains")
    if len(config.bands) > 1:
        raise ValueError(f"{where}.bands has {len(config.bands)} entries; the layer blends its gains into one band "
                         "(give at most one)")
    for i, band in enumerate(config.bands):
        band.validate(config.gains, f"{where}.bands[{i}]")


def stance_band(config) -> StanceBand | None:
    """The band a stance-layer configuration's system blends into (None: one set of gains at every speed)."""
    return config.bands[0] if config.bands else None


__all__ = ["Controller", "ExplicitPd", "PitchBalance", "PlantPd", "Stack", "Stack3d", "StanceLayer", "WholeBody",
           "stance_band"]

"""The quadruped of the paper's Table 3 as an SDFormat model, its loader and its joint map.

The SDF in ``models/quadruped.sdf`` is rendered by :func:`quadruped_sdf` (a test checks that the
committed file equals the rendering with default contact parameters). Segment assignment of
Table 3's unlabelled rows, the joint-sign reasoning and the frames are documented in
``docs/model.md``.

Frames: world x forward, y left, z up. Every leg joint turns about the body's +y (lateral) axis,
and every joint's zero is the segment hanging straight down; so a positive model angle swings the
distal segment *backward* (a point at -L z moves to x = -L sin q).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core.params import JOINT_NAMES, LEGS, leg_is_front, leg_joints
from .joint_map import JointMap

MODEL_PATH = Path(__file__).resolve().parent.parent / "models" / "quadruped.sdf"
MODEL_NAME = "quadruped"
#: the 3-D model (one ab/adduction joint per leg, beyond the paper; docs/model.md, "The 3-D model")
MODEL_3D_PATH = MODEL_PATH.with_name("quadruped_3d.sdf")
MODEL_3D_NAME = "quadruped_3d"

#: Table 3 rows in the paper's order, (length m, mass kg, moment of inertia kg m^2), with the
#: segment each row is assigned to (docs/model.md gives the reasoning).
TABLE3: tuple[tuple[str, float, float, float], ...] = (
    ("head", 0.2, 1.0, 0.3),
    ("trunk", 0.35, 5.0, 0.5),  # front (thoracic) half; the base body
    ("trunk_hind", 0.35, 2.0, 0.5),  # hind (lumbar) half, welded to the trunk
    ("upper_arm", 0.2, 0.5, 0.3),  # shoulder -> elbow
    ("forearm", 0.2, 0.3, 0.2),  # elbow -> wrist
    ("front_paw", 0.1, 0.2, 0.1),  # wrist -> foot
    ("thigh", 0.2, 3.0, 0.3),  # hip -> knee
    ("shank", 0.2, 2.0, 0.2),  # knee -> hock
    ("hind_paw", 0.1, 0.5, 0.1),  # hock -> foot
)
_ROW = {name: (length, mass, inertia) for name, length, mass, inertia in TABLE3}
FRONT_SEGMENTS = ("upper_arm", "forearm", "front_paw")
HIND_SEGMENTS = ("thigh", "shank", "hind_paw")

#: shoulder-to-hip distance: the paper's body length (Table 1's normalisation)
BODY_LENGTH = 0.6
TRUNK_WIDTH = 0.2
TRUNK_HEIGHT = 0.12
#: lateral offset of the leg planes from the mid-sagittal plane
LEG_Y = 0.13
FOOT_RADIUS = 0.02
#: collision spheres at elbows and knees: their touching the ground means a fall
KNEE_RADIUS = 0.025

#: mass of the whole model (sum of the Table 3 rows, legs counted four times)
TOTAL_MASS = (_ROW["head"][1] + _ROW["trunk"][1] + _ROW["trunk_hind"][1]
              + 2 * sum(_ROW[s][1] for s in FRONT_SEGMENTS) + 2 * sum(_ROW[s][1] for s in HIND_SEGMENTS))

#: joint position limits in *paper* convention (rad), generous around the ranges eqs 2-7 cover
#: up to max_speed (docs/model.md): shoulder/hip from the vertical, the others anthropometric.
PAPER_LIMITS = {
    "shoulder": (-1.4, 1.0), "elbow": (-0.3, 1.9), "wrist": (-1.4, 1.6),
    "hip": (-1.5, 1.0), "knee": (-0.4, 1.6), "hock": (-0.5, 1.8),
}
#: effort limits (N m): a geared brushless actuator of a 20 kg robot
EFFORT_LIMITS = {"shoulder": 250.0, "elbow": 200.0, "wrist": 120.0, "hip": 250.0, "knee": 200.0, "hock": 120.0}
#: velocity limits (rad/s), declared in the SDF (Drake does not enforce them in simulation)
VELOCITY_LIMIT = 30.0

#: model-sign of each joint (q_model = sign * q_paper); see the module docstring and docs/model.md.
#: Shoulder/hip: paper positive = foot forward -> -1. Elbow: flexion swings the forearm forward
#: (the olecranon points back) -> -1. Wrist (carpus): flexion folds the paw backward -> +1.
#: Knee (stifle): flexion swings the shank backward (the patella points forward) -> +1.
#: Hock (tarsus): flexion swings the metatarsus forward (the calcaneus points back) -> -1.
JOINT_SIGN = {"shoulder": -1.0, "elbow": -1.0, "wrist": 1.0, "hip": -1.0, "knee": 1.0, "hock": -1.0}

QUADRUPED_JOINT_MAP = JointMap(
    sign=np.array([JOINT_SIGN[n.split("_", 1)[1]] for n in JOINT_NAMES]),
    offset=np.zeros(len(JOINT_NAMES)),
)

# --- the ab/adduction joints of the 3-D model: beyond the paper (its section 6 names them as the next
# step), so every number below is a documented choice (docs/model.md, docs/paper-notes.md) ---
#: ``<leg>_abduction``, LEGS order; a hip-roll joint at each shoulder/hip about the trunk's +x axis
ABDUCTION_JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_abduction" for leg in LEGS)
#: the 3-D model's 16 actuated joints in actuator order: the 12 sagittal ones (JOINT_NAMES, so the
#: generator's outputs stay the first 12 actuators) and then the 4 abduction joints
JOINT_NAMES_3D: tuple[str, ...] = JOINT_NAMES + ABDUCTION_JOINT_NAMES
#: position range (rad, model convention; +x rotation: positive swings the foot to +y, i.e. away from
#: the body on the left legs and under it on the right ones). A dog's hip ab/adduction spans about
#: +-0.5 rad; a Raibert step of 0.1 m at 0.5 m leg length needs 0.2 rad.
ABDUCTION_LIMITS = (-0.5, 0.5)
#: N m: a lateral ground force of mu fz ~ 100 N at the 0.5 m leg is 50 N m; 3x margin as the sagittal joints
ABDUCTION_EFFORT = 150.0
#: the hip-roll link between the trunk and the proximal segment: it sits at the joint (zero length, so
#: Table 3's segments and the leg geometry are unchanged), with a small mass and inertia (a solid
#: sphere of 0.1 kg and r = 0.05 m: 2/5 m r^2 = 1e-4 kg m^2) so the tree has no massless body
ABDUCTION_LINK_MASS = 0.1
ABDUCTION_LINK_INERTIA = 1.0e-4
ABDUCTION_LINK_RADIUS = 0.03  # visual only
#: mass of the 3-D model: Table 3's 21 kg plus the four hip-roll links
TOTAL_MASS_3D = TOTAL_MASS + 4 * ABDUCTION_LINK_MASS

LEG_COLOURS = {  # rgba: left legs warm, right legs cool; front saturated, hind lighter
    "lf": (0.85, 0.10, 0.10, 1.0), "lh": (0.95, 0.60, 0.10, 1.0),
    "rf": (0.10, 0.25, 0.85, 1.0), "rh": (0.10, 0.70, 0.70, 1.0),
}


@dataclass(frozen=True)
class ContactParams:
    """Compliant point-contact parameters of the feet (and of the fall-detecting spheres)."""

    friction: float = 1.0
    #: N/m; a foot carries ~50 N in a walk, so ~1 mm of penetration
    stiffness: float = 5.0e4
    #: Hunt-Crossley dissipation, s/m (used by the "similar"/"lagged" approximations)
    dissipation: float = 2.0
    #: linear dissipation time scale of SAP's compliant contact, s
    relaxation_time: float = 0.01


def segment_names(leg: str) -> tuple[str, ...]:
    return FRONT_SEGMENTS if leg_is_front(leg) else HIND_SEGMENTS


def link_name(leg: str, segment: str) -> str:
    return f"{leg}_{segment}"


def abduction_link_name(leg: str) -> str:
    """The 3-D model's hip-roll link of ``leg`` (between the trunk and the proximal segment)."""
    return f"{leg}_abduction_link"


def foot_link_names() -> tuple[str, ...]:
    """The link carrying each foot sphere, in LEGS order (LF, LH, RF, RH)."""
    return tuple(link_name(leg, segment_names(leg)[-1]) for leg in LEGS)


def leg_lengths(leg: str) -> tuple[float, float, float]:
    return tuple(_ROW[s][0] for s in segment_names(leg))  # type: ignore[return-value]


def _rgba(c) -> str:
    return " ".join(f"{x:g}" for x in c)


def _inertial(mass: float, inertia: float, com: tuple[float, float, float]) -> str:
    # Table 3 gives one moment of inertia per segment; it is used about all three axes (a valid
    # inertia; only the lateral one matters on the planar base).
    x, y, z = com
    return f"""      <inertial>
        <pose>{x:g} {y:g} {z:g} 0 0 0</pose>
        <mass>{mass:g}</mass>
        <inertia><ixx>{inertia:g}</ixx><iyy>{inertia:g}</iyy><izz>{inertia:g}</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>
      </inertial>
"""


def _proximity(c: ContactParams) -> str:
    return f"""          <drake:proximity_properties>
            <drake:point_contact_stiffness>{c.stiffness:g}</drake:point_contact_stiffness>
            <drake:hunt_crossley_dissipation>{c.dissipation:g}</drake:hunt_crossley_dissipation>
            <drake:relaxation_time>{c.relaxation_time:g}</drake:relaxation_time>
            <drake:mu_dynamic>{c.friction:g}</drake:mu_dynamic>
            <drake:mu_static>{c.friction:g}</drake:mu_static>
          </drake:proximity_properties>
"""


def quadruped_sdf(contact: ContactParams | None = None, abduction: bool = False) -> str:
    """The model's SDFormat text: the planar-legged Table 3 robot, or with ``abduction=True`` the 3-D
    model (a hip-roll joint ``<leg>_abduction`` about the trunk's +x between the trunk and each leg's
    proximal segment, on a small link at the joint; docs/model.md, "The 3-D model")."""
    c = contact or ContactParams()
    half = BODY_LENGTH / 2.0
    if abduction:
        header = """<!-- GENERATED by drake_gait.model.quadruped_sdf(abduction=True); edit the template, then run
     `.venv/bin/python -m drake_gait.model` to rewrite this file. See docs/model.md ("The 3-D model"). -->"""
    else:
        header = """<!-- GENERATED by drake_gait.model.quadruped_sdf(); edit the template, then run
     `.venv/bin/python -m drake_gait.model` to rewrite this file. See docs/model.md. -->"""
    out = [f"""<?xml version="1.0"?>
{header}
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="{MODEL_3D_NAME if abduction else MODEL_NAME}">
"""]
    roll_joints = []
    # trunk: the front (thoracic) half of Table 3; frame at the mid-point between shoulders and hips
    t_len, t_mass, t_inertia = _ROW["trunk"]
    h_len, h_mass, h_inertia = _ROW["trunk_hind"]
    out.append(f"""    <link name="trunk">
{_inertial(t_mass, t_inertia, (t_len / 2.0, 0.0, 0.0))}      <visual name="trunk_visual">
        <pose>{t_len / 2.0:g} 0 0 0 0 0</pose>
        <geometry><box><size>{t_len:g} {TRUNK_WIDTH:g} {TRUNK_HEIGHT:g}</size></box></geometry>
        <material><diffuse>0.45 0.45 0.5 1</diffuse></material>
      </visual>
      <collision name="trunk_collision">
        <pose>{t_len / 2.0:g} 0 0 0 0 0</pose>
        <geometry><box><size>{t_len:g} {TRUNK_WIDTH:g} {TRUNK_HEIGHT:g}</size></box></geometry>
{_proximity(c)}      </collision>
    </link>
    <link name="trunk_hind">
{_inertial(h_mass, h_inertia, (-h_len / 2.0, 0.0, 0.0))}      <visual name="trunk_hind_visual">
        <pose>{-h_len / 2.0:g} 0 0 0 0 0</pose>
        <geometry><box><size>{h_len:g} {TRUNK_WIDTH * 0.9:g} {TRUNK_HEIGHT * 0.9:g}</size></box></geometry>
        <material><diffuse>0.6 0.6 0.65 1</diffuse></material>
      </visual>
      <collision name="trunk_hind_collision">
        <pose>{-h_len / 2.0:g} 0 0 0 0 0</pose>
        <geometry><box><size>{h_len:g} {TRUNK_WIDTH * 0.9:g} {TRUNK_HEIGHT * 0.9:g}</size></box></geometry>
{_proximity(c)}      </collision>
    </link>
    <joint name="trunk_hind_weld" type="fixed">
      <parent>trunk</parent>
      <child>trunk_hind</child>
    </joint>
""")
    hd_len, hd_mass, hd_inertia = _ROW["head"]
    out.append(f"""    <link name="head">
      <pose relative_to="trunk">{t_len + hd_len / 2.0:g} 0 {TRUNK_HEIGHT / 2.0:g} 0 0 0</pose>
{_inertial(hd_mass, hd_inertia, (0.0, 0.0, 0.0))}      <visual name="head_visual">
        <geometry><box><size>{hd_len:g} {0.6 * TRUNK_WIDTH:g} {TRUNK_HEIGHT:g}</size></box></geometry>
        <material><diffuse>0.3 0.3 0.35 1</diffuse></material>
      </visual>
      <collision name="head_collision">
        <geometry><box><size>{hd_len:g} {0.6 * TRUNK_WIDTH:g} {TRUNK_HEIGHT:g}</size></box></geometry>
{_proximity(c)}      </collision>
    </link>
    <joint name="head_weld" type="fixed">
      <parent>trunk</parent>
      <child>head</child>
    </joint>
""")
    for leg in LEGS:
        x0 = half if leg_is_front(leg) else -half
        y0 = LEG_Y if leg.startswith("l") else -LEG_Y
        parent, z_parent = "trunk", 0.0
        rgba = LEG_COLOURS[leg]
        if abduction:
            roll = abduction_link_name(leg)
            out.append(f"""    <link name="{roll}">
      <pose relative_to="trunk">{x0:g} {y0:g} 0 0 0 0</pose>
{_inertial(ABDUCTION_LINK_MASS, ABDUCTION_LINK_INERTIA, (0.0, 0.0, 0.0))}      <visual name="{roll}_visual">
        <geometry><sphere><radius>{ABDUCTION_LINK_RADIUS:g}</radius></sphere></geometry>
        <material><diffuse>{_rgba(rgba)}</diffuse></material>
      </visual>
    </link>
""")
            lo, hi = ABDUCTION_LIMITS
            # declared after the 12 sagittal joints: Drake numbers the actuators in declaration order
            roll_joints.append(f"""    <joint name="{leg}_abduction" type="revolute">
      <parent>trunk</parent>
      <child>{roll}</child>
      <axis>
        <xyz>1 0 0</xyz>
        <limit>
          <lower>{lo:g}</lower>
          <upper>{hi:g}</upper>
          <effort>{ABDUCTION_EFFORT:g}</effort>
          <velocity>{VELOCITY_LIMIT:g}</velocity>
        </limit>
      </axis>
    </joint>
""")
            parent = roll
        for k, (joint, seg) in enumerate(zip(leg_joints(leg), segment_names(leg))):
            length, mass, inertia = _ROW[seg]
            name = link_name(leg, seg)
            if k == 0 and abduction:
                pose = f'<pose relative_to="{parent}">0 0 0 0 0 0</pose>'
            elif k == 0:
                pose = f'<pose relative_to="trunk">{x0:g} {y0:g} 0 0 0 0</pose>'
            else:
                pose = f'<pose relative_to="{parent}">0 0 {z_parent:g} 0 0 0</pose>'
            width = 0.045 - 0.008 * k
            shade = 1.0 - 0.18 * k
            colour = (rgba[0] * shade, rgba[1] * shade, rgba[2] * shade, 1.0)
            extra = ""
            if k == len(segment_names(leg)) - 1:
                extra = f"""      <collision name="{leg}_foot_collision">
        <pose>0 0 {-length:g} 0 0 0</pose>
        <geometry><sphere><radius>{FOOT_RADIUS:g}</radius></sphere></geometry>
{_proximity(c)}      </collision>
      <visual name="{leg}_foot_visual">
        <pose>0 0 {-length:g} 0 0 0</pose>
        <geometry><sphere><radius>{FOOT_RADIUS:g}</radius></sphere></geometry>
        <material><diffuse>0.1 0.1 0.1 1</diffuse></material>
      </visual>
"""
            elif k == 1:
                extra = f"""      <collision name="{name}_joint_collision">
        <geometry><sphere><radius>{KNEE_RADIUS:g}</radius></sphere></geometry>
{_proximity(c)}      </collision>
"""
            lo, hi = PAPER_LIMITS[joint]
            sign = JOINT_SIGN[joint]
            mlo, mhi = sorted((sign * lo, sign * hi))
            out.append(f"""    <link name="{name}">
      {pose}
{_inertial(mass, inertia, (0.0, 0.0, -length / 2.0))}      <visual name="{name}_visual">
        <pose>0 0 {-length / 2.0:g} 0 0 0</pose>
        <geometry><box><size>{width:g} {width:g} {length:g}</size></box></geometry>
        <material><diffuse>{_rgba(colour)}</diffuse></material>
      </visual>
{extra}    </link>
    <joint name="{leg}_{joint}" type="revolute">
      <parent>{parent}</parent>
      <child>{name}</child>
      <axis>
        <xyz>0 1 0</xyz>
        <limit>
          <lower>{mlo:g}</lower>
          <upper>{mhi:g}</upper>
          <effort>{EFFORT_LIMITS[joint]:g}</effort>
          <velocity>{VELOCITY_LIMIT:g}</velocity>
        </limit>
      </axis>
    </joint>
""")
            parent, z_parent = name, -length
    out.extend(roll_joints)
    members = ["trunk", "trunk_hind", "head"] + [link_name(leg, s) for leg in LEGS for s in segment_names(leg)]
    if abduction:
        members += [abduction_link_name(leg) for leg in LEGS]
    member_xml = "".join(f"      <drake:member>{m}</drake:member>\n" for m in members)
    out.append(f"""    <!-- the robot never collides with itself: only with the ground -->
    <drake:collision_filter_group name="robot">
{member_xml}      <drake:ignored_collision_filter_group>robot</drake:ignored_collision_filter_group>
    </drake:collision_filter_group>
  </model>
</sdf>
""")
    return "".join(out)


def write_model(path: Path = MODEL_PATH) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(quadruped_sdf())


def write_model_3d(path: Path = MODEL_3D_PATH) -> None:
    """Rewrite the 3-D model's SDF and its URDF (``models/quadruped_3d.urdf``, drake_gait.urdf)."""
    from .urdf import URDF_3D_PATH, quadruped_urdf

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(quadruped_sdf(abduction=True))
    URDF_3D_PATH.write_text(quadruped_urdf())


# ---------------------------------------------------------------------------------------------
# Drake side (imported lazily so that the pure-numpy parts of this module stay Drake-free)
# ---------------------------------------------------------------------------------------------

#: frame of the planar base, fixed in the world: its x-y plane is the world's x-z plane, so the
#: PlanarJoint's coordinates are (x forward, z up, theta); theta turns about -y (nose up positive).
PLANAR_BASE_COORDINATES = ("x", "z", "pitch_nose_up")


def add_quadruped(plant, base: str = "planar", contact: ContactParams | None = None,
                  name: str | None = None, abduction: bool = False):
    """Parse the quadruped into ``plant`` (before Finalize) and attach its base.

    ``base="planar"``: a PlanarJoint keeps the trunk in the world's x-z plane (x, z, pitch), the
    paper's sagittal model. ``base="free"``: the trunk floats freely (6 dof).
    ``abduction=True``: the 3-D model (16 actuated joints, :data:`JOINT_NAMES_3D`), named
    ``quadruped_3d`` unless ``name`` says otherwise; its natural base is ``"free"``.
    Returns the ModelInstanceIndex.
    """
    from pydrake.math import RigidTransform, RollPitchYaw
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.tree import PlanarJoint

    if base not in ("planar", "free"):
        raise ValueError(f"base = {base!r} must be 'planar' or 'free'")
    parser = Parser(plant)
    parser.SetAutoRenaming(True)
    (model,) = parser.AddModelsFromString(quadruped_sdf(contact, abduction=abduction), "sdf")
    own_name = MODEL_3D_NAME if abduction else MODEL_NAME
    if name is not None and name != own_name:
        plant.RenameModelInstance(model, name)
    if base == "planar":
        trunk = plant.GetBodyByName("trunk", model)
        x_wf = RigidTransform(RollPitchYaw(np.pi / 2.0, 0.0, 0.0), np.zeros(3))
        frame_f = plant.AddFrame(_fixed_frame("planar_base_F", plant.world_frame(), x_wf))
        frame_m = plant.AddFrame(_fixed_frame("planar_base_M", trunk.body_frame(), x_wf))
        plant.AddJoint(PlanarJoint("planar_base", frame_f, frame_m))
    return model


def _fixed_frame(name, parent, x_pf):
    from pydrake.multibody.tree import FixedOffsetFrame

    return FixedOffsetFrame(name, parent, x_pf)


def joint_indices(plant, model) -> list:
    """The 12 leg joints in JOINT_NAMES order."""
    return [plant.GetJointByName(n, model) for n in JOINT_NAMES]


def set_leg_positions(plant, context, model, q_model) -> None:
    for joint, q in zip(joint_indices(plant, model), q_model):
        joint.set_angle(context, float(q))


def foot_positions(plant, context, model) -> np.ndarray:
    """World positions (4, 3) of the foot-sphere centres, LEGS order."""
    out = np.empty((4, 3))
    for i, leg in enumerate(LEGS):
        seg = segment_names(leg)[-1]
        body = plant.GetBodyByName(link_name(leg, seg), model)
        x_wb = plant.EvalBodyPoseInWorld(context, body)
        out[i] = x_wb.multiply(np.array([0.0, 0.0, -_ROW[seg][0]]))
    return out


def set_base_pose(plant, context, model, base: str, x: float, z: float, pitch_nose_up: float = 0.0,
                  vx: float = 0.0) -> None:
    """Place the trunk frame at (x, 0, z) with the given pitch and forward speed."""
    from pydrake.math import RigidTransform, RollPitchYaw

    trunk = plant.GetBodyByName("trunk", model)
    if base == "planar":
        joint = plant.GetJointByName("planar_base", model)
        joint.set_translation(context, np.array([x, z]))
        joint.set_rotation(context, pitch_nose_up)
        joint.set_translational_velocity(context, np.array([vx, 0.0]))
    else:
        plant.SetFreeBodyPose(context, trunk, RigidTransform(RollPitchYaw(0.0, -pitch_nose_up, 0.0), [x, 0.0, z]))
        from pydrake.multibody.math import SpatialVelocity

        plant.SetFreeBodySpatialVelocity(context, trunk, SpatialVelocity(np.zeros(3), np.array([vx, 0.0, 0.0])))


def standing_height(plant, context, model) -> float:
    """Trunk height that puts the lowest foot sphere exactly on the ground at the current legs."""
    feet = foot_positions(plant, context, model)
    trunk_z = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("trunk", model)).translation()[2]
    return float(trunk_z - feet[:, 2].min() + FOOT_RADIUS)


def abduction_joints(plant, model) -> list:
    """The 3-D model's 4 abduction joints, LEGS order."""
    return [plant.GetJointByName(n, model) for n in ABDUCTION_JOINT_NAMES]


if __name__ == "__main__":
    write_model()
    print(f"wrote {MODEL_PATH}")
    write_model_3d()
    print(f"wrote {MODEL_3D_PATH} and its URDF")

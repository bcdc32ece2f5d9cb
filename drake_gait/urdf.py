"""A URDF of the 3-D quadruped, generated from its SDFormat rendering (for ROS users).

The SDF (:func:`drake_gait.model.quadruped_sdf`) stays the one template: :func:`sdf_to_urdf` translates
it element by element, so the two files cannot drift apart (tests/test_model_3d.py also parses both
with Drake and compares masses, joints, limits, actuators and the zero-pose body poses).

What the translation relies on, and checks (ValueError otherwise): every pose in the SDF is a pure
translation (the model is built from translated frames only), so a URDF joint's origin is the child
link's position minus the parent's; geometries are boxes and spheres; joints are fixed or revolute.

Drake-specific contact data go into Drake's URDF extensions (``drake:proximity_properties`` with
``value=`` attributes, ``drake:collision_filter_group``), which other URDF parsers ignore. Actuators
become ``transmission`` elements (ros_control's SimpleTransmission, effort interface) in the SDF's
actuator order, so Drake numbers the URDF's actuators as the SDF's.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .model import MODEL_3D_PATH, ContactParams, quadruped_sdf

URDF_3D_PATH = MODEL_3D_PATH.with_suffix(".urdf")
_DRAKE_NS = "http://drake.mit.edu"
_D = "{" + _DRAKE_NS + "}"


def _floats(text: str | None, n: int, what: str) -> np.ndarray:
    vals = np.array([float(v) for v in (text or "").split()])
    if vals.size != n:
        raise ValueError(f"{what} = {text!r}: expected {n} numbers (drake_gait.urdf)")
    return vals


def _translation(pose_el, what: str) -> tuple[np.ndarray, str | None]:
    """(xyz, relative_to) of an SDF <pose>; the URDF translation needs zero rotations."""
    if pose_el is None:
        return np.zeros(3), None
    vals = _floats(pose_el.text, 6, f"<pose> of {what}")
    if np.any(vals[3:] != 0.0):
        raise ValueError(f"<pose> of {what} = {pose_el.text!r} rotates: sdf_to_urdf translates translated frames only")
    return vals[:3], pose_el.get("relative_to")


def _fmt(v) -> str:
    return " ".join(f"{float(x):g}" for x in v)


def _geometry(parent, geom_el, what: str) -> None:
    out = ET.SubElement(parent, "geometry")
    box, sphere = geom_el.find("box"), geom_el.find("sphere")
    if box is not None:
        ET.SubElement(out, "box", size=_fmt(_floats(box.findtext("size"), 3, f"box size of {what}")))
    elif sphere is not None:
        ET.SubElement(out, "sphere", radius=f"{float(sphere.findtext('radius')):g}")
    else:
        raise ValueError(f"geometry of {what} is neither a box nor a sphere: sdf_to_urdf handles those only")


def sdf_to_urdf(sdf_text: str) -> str:
    """The URDF text of the model in ``sdf_text`` (this package's SDF; see the module docstring)."""
    root = ET.fromstring(sdf_text)
    model = root.find("model")
    if model is None:
        raise ValueError("sdf_text has no <model>: sdf_to_urdf expects drake_gait.model.quadruped_sdf()'s output")
    links = {el.get("name"): el for el in model.findall("link")}
    joints = model.findall("joint")
    parent_of = {j.findtext("child"): j.findtext("parent") for j in joints}

    positions: dict[str, np.ndarray] = {}

    def position(name: str) -> np.ndarray:
        # a link's frame in the model frame: its pose's relative_to frame (default: the model) plus the offset
        if name not in positions:
            xyz, rel = _translation(links[name].find("pose"), f"link {name}")
            positions[name] = xyz + (position(rel) if rel else np.zeros(3))
        return positions[name]

    robot = ET.Element("robot", {"name": model.get("name"), "xmlns:drake": _DRAKE_NS})
    for name, link_el in links.items():
        link = ET.SubElement(robot, "link", name=name)
        inertial_el = link_el.find("inertial")
        if inertial_el is not None:
            inertial = ET.SubElement(link, "inertial")
            xyz, _ = _translation(inertial_el.find("pose"), f"inertial of {name}")
            ET.SubElement(inertial, "origin", xyz=_fmt(xyz), rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=f"{float(inertial_el.findtext('mass')):g}")
            i_el = inertial_el.find("inertia")
            ET.SubElement(inertial, "inertia", {k: f"{float(i_el.findtext(k)):g}"
                                                for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")})
        for vis_el in link_el.findall("visual"):
            what = f"visual {vis_el.get('name')}"
            vis = ET.SubElement(link, "visual", name=vis_el.get("name"))
            xyz, _ = _translation(vis_el.find("pose"), what)
            ET.SubElement(vis, "origin", xyz=_fmt(xyz), rpy="0 0 0")
            _geometry(vis, vis_el.find("geometry"), what)
            diffuse = vis_el.findtext("material/diffuse")
            if diffuse is not None:
                mat = ET.SubElement(vis, "material", name=f"{vis_el.get('name')}_material")
                ET.SubElement(mat, "color", rgba=_fmt(_floats(diffuse, 4, f"diffuse of {what}")))
        for col_el in link_el.findall("collision"):
            what = f"collision {col_el.get('name')}"
            col = ET.SubElement(link, "collision", name=col_el.get("name"))
            xyz, _ = _translation(col_el.find("pose"), what)
            ET.SubElement(col, "origin", xyz=_fmt(xyz), rpy="0 0 0")
            _geometry(col, col_el.find("geometry"), what)
            props_el = col_el.find(_D + "proximity_properties")
            if props_el is not None:
                props = ET.SubElement(col, "drake:proximity_properties")
                for p in props_el:
                    ET.SubElement(props, "drake:" + p.tag.removeprefix(_D), value=f"{float(p.text):g}")
    actuated = []
    for j in joints:
        name, kind = j.get("name"), j.get("type")
        parent, child = parent_of[j.findtext("child")], j.findtext("child")
        if kind not in ("fixed", "revolute"):
            raise ValueError(f"joint {name} has type {kind!r}: sdf_to_urdf translates fixed and revolute joints only")
        joint = ET.SubElement(robot, "joint", name=name, type=kind)
        # every frame is a translation of the model frame, so the child's origin in the parent is a difference
        ET.SubElement(joint, "origin", xyz=_fmt(position(child) - position(parent)), rpy="0 0 0")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        if kind == "revolute":
            ET.SubElement(joint, "axis", xyz=_fmt(_floats(j.findtext("axis/xyz"), 3, f"axis of {name}")))
            lim = j.find("axis/limit")
            ET.SubElement(joint, "limit", {k: f"{float(lim.findtext(k)):g}" for k in ("lower", "upper", "effort", "velocity")})
            if float(lim.findtext("effort")) > 0.0:
                actuated.append(name)
    for name in actuated:  # Drake's SDF parser makes one actuator per joint with an effort limit, in this order
        tr = ET.SubElement(robot, "transmission", name=f"{name}_transmission")
        ET.SubElement(tr, "type").text = "transmission_interface/SimpleTransmission"
        jt = ET.SubElement(tr, "joint", name=name)
        ET.SubElement(jt, "hardwareInterface").text = "hardware_interface/EffortJointInterface"
        act = ET.SubElement(tr, "actuator", name=name)
        ET.SubElement(act, "mechanicalReduction").text = "1"
    for group_el in model.findall(_D + "collision_filter_group"):
        group = ET.SubElement(robot, "drake:collision_filter_group", name=group_el.get("name"))
        for m in group_el.findall(_D + "member"):
            ET.SubElement(group, "drake:member", link=m.text)
        for ig in group_el.findall(_D + "ignored_collision_filter_group"):
            ET.SubElement(group, "drake:ignored_collision_filter_group", name=ig.text)
    ET.indent(robot, space="  ")
    return ('<?xml version="1.0"?>\n'
            "<!-- GENERATED by drake_gait.urdf.quadruped_urdf() from drake_gait.model.quadruped_sdf(abduction=True);\n"
            "     edit the SDF template, then run `.venv/bin/python -m drake_gait.model`. See docs/model.md. -->\n"
            + ET.tostring(robot, encoding="unicode") + "\n")


def quadruped_urdf(contact: ContactParams | None = None) -> str:
    """The 3-D model (``quadruped_sdf(contact, abduction=True)``) as URDF text."""
    return sdf_to_urdf(quadruped_sdf(contact, abduction=True))


def write_urdf(path: Path = URDF_3D_PATH) -> None:
    path.write_text(quadruped_urdf())

"""Reading robot descriptions safely: URDF structure, MJCF joints, and the main chain of a tree.

:func:`read_urdf_tree` checks a URDF before Pinocchio reads it (Pinocchio accepts a joint named twice,
an unknown type, a link with two parents, ... silently or with a raw exception): a regular file of at
most :data:`~robomech.control.plants.MAX_URDF_BYTES` without a DTD; one ``<robot>``; unique link and
joint names; joint types ``revolute``, ``continuous``, ``prismatic`` or ``fixed`` (``floating`` and
``planar`` are refused: a fixed-base arm); a revolute or prismatic joint needs its ``<limit>``, and a limit
of an actuated joint has ``effort`` and ``velocity`` (both >= 0), finite numbers and ``lower <= upper``;
every joint with an existing parent and child link, no link with two parents, one root, every link
reachable; ``<dynamics damping friction>`` finite and non-negative; every ``origin`` finite, every
actuated joint's axis finite and non-zero; and, for every link an actuated joint moves, an
``<inertial>`` with a finite mass in ``[0, MAX_LINK_MASS]`` whose inertia (about the CoM; entries at most
``MAX_LINK_INERTIA``) is positive semi-definite and, for a massive link, satisfies the triangle inequality
of its principal moments (``I1 + I2 >= I3``; a massless link needs none). Links fixed to the base do not
move and are not checked. Errors name the file, the link or joint and the rule
(:class:`~robomech.core.errors.ModelValidationError`, exit 2).

:func:`main_chain` picks the serial chain of a tree: the path from the root with the most actuated
joints (revolute, continuous, prismatic; not ``<mimic>``), never entering a finger/gripper branch (an
actuated joint, or the child link of a fixed joint, whose name matches :data:`FINGER_PATTERN`), continued through fixed joints to its deepest link:
the default payload link. Ties go to the first in the file. Actuated joints off the chain are locked at
zero (reported).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from robomech.control.plants import _urdf_numbers as _numbers  # one parser of URDF number lists
from robomech.core.errors import ModelValidationError

#: names of gripper/finger branches, never the main chain
FINGER_PATTERN = re.compile(r"finger|gripper|thumb|knuckle|claw|jaw|pinky|palm_|_palm|index_|middle_|ring_",
                            re.IGNORECASE)
ACTUATED = ("revolute", "continuous", "prismatic")
KNOWN_TYPES = ACTUATED + ("fixed", "floating", "planar")
#: the most joints a description may have
MAX_JOINTS = 1000
#: bounds of a link's mass (kg) and inertia entries (kg m^2): far above any arm's, far below overflow
MAX_LINK_MASS = 1e6
MAX_LINK_INERTIA = 1e6


def read_xml(path, root_tag: str, what: str):
    """Parse a robot description file (regular file, size-capped, no DTD/entities); return its root."""
    import xml.etree.ElementTree as ET

    from robomech.control.plants import MAX_URDF_BYTES

    from robomech.core.config import read_user_file

    f = str(path)
    raw = read_user_file(f, MAX_URDF_BYTES, what, ModelValidationError)
    if b"<!DOCTYPE" in raw or b"<!ENTITY" in raw:
        raise ModelValidationError(f, None, "", f"DTDs and entities are not allowed in a {what}")
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as e:
        raise ModelValidationError(f, None, "", f"not well-formed XML ({e})") from None
    if root.tag != root_tag:
        raise ModelValidationError(f, repr(root.tag[:40]), "", f"the root element must be <{root_tag}>")
    return root


@dataclass
class JointInfo:
    name: str
    type: str
    parent: str
    child: str
    mimic: bool = False
    damping: float = 0.0
    friction: float = 0.0


@dataclass
class UrdfTree:
    """The checked structure of a URDF: links in file order, joints by name, the root link."""

    path: str
    links: list
    joints: dict
    root: str
    children: dict = field(default_factory=dict)  # link -> [joint names]
    massless: list = field(default_factory=list)


def _dyn(el, attr, where):
    v = el.get(attr)
    if v is None:
        return 0.0
    try:
        x = float(v)
    except ValueError:
        raise ModelValidationError(f"{where}.dynamics.{attr}", repr(v[:20]), "", "must be a number") from None
    if not (np.isfinite(x) and x >= 0):
        raise ModelValidationError(f"{where}.dynamics.{attr}", x, "N m s/rad" if attr == "damping" else "N m",
                                   "must be finite and non-negative")
    return x


def read_urdf_tree(path) -> UrdfTree:
    """Check a URDF's structure and inertials (module docstring); return its tree."""
    f = str(path)
    root = read_xml(f, "robot", "URDF")
    links = []
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise ModelValidationError(f"{f}: link #{len(links) + 1}", None, "", "has no name")
        if name in links:
            raise ModelValidationError(f"{f}: link {name!r}", None, "", "a link is named twice")
        links.append(name)
    if not links:
        raise ModelValidationError(f, None, "", "has no <link>")
    joints: dict[str, JointInfo] = {}
    parent_of: dict[str, str] = {}
    elems = root.findall("joint")
    if len(elems) > MAX_JOINTS:
        raise ModelValidationError(f, len(elems), "joints", f"at most {MAX_JOINTS} joints")
    for el in elems:
        name = el.get("name")
        where = f"{f}: joint {name!r}"
        if not name:
            raise ModelValidationError(f"{f}: joint #{len(joints) + 1}", None, "", "has no name")
        if name in joints:
            raise ModelValidationError(where, None, "", "a joint is named twice")
        jtype = el.get("type")
        if jtype not in KNOWN_TYPES:
            raise ModelValidationError(f"{where}.type", repr(jtype), "", f"unknown joint type (known: "
                                       f"{', '.join(KNOWN_TYPES)})")
        if jtype in ("floating", "planar"):
            raise ModelValidationError(f"{where}.type", jtype, "", "not supported: a fixed-base arm has revolute, "
                                       "continuous, prismatic or fixed joints")
        ends = {}
        for tag in ("parent", "child"):
            e = el.find(tag)
            ln = None if e is None else e.get("link")
            if ln is None:
                raise ModelValidationError(f"{where}.{tag}", None, "", f"missing <{tag} link=...>")
            if ln not in links:
                raise ModelValidationError(f"{where}.{tag}", repr(ln), "", "names no link of this file")
            ends[tag] = ln
        if ends["child"] in parent_of:
            raise ModelValidationError(f"{f}: link {ends['child']!r}", None, "", f"has two parent joints "
                                       f"({parent_of[ends['child']]!r} and {name!r}): not a tree")
        if ends["child"] == ends["parent"]:
            raise ModelValidationError(where, None, "", "joins a link to itself")
        parent_of[ends["child"]] = name
        if jtype in ("revolute", "prismatic") and el.find("limit") is None:
            raise ModelValidationError(f"{where}.limit", None, "", f"a {jtype} joint needs <limit> (URDF)")
        if jtype in ACTUATED:
            for lim in el.findall("limit"):
                _check_limit(lim, jtype, f"{where}.limit")
        dyn = el.find("dynamics")
        joints[name] = JointInfo(name, jtype, ends["parent"], ends["child"], el.find("mimic") is not None,
                                 _dyn(dyn, "damping", where) if dyn is not None else 0.0,
                                 _dyn(dyn, "friction", where) if dyn is not None else 0.0)
    roots = [ln for ln in links if ln not in parent_of]
    if len(roots) != 1:
        raise ModelValidationError(f, [r for r in roots[:5]] if roots else None, "", "must have exactly one root link "
                                   "(a link that is no joint's child)" + (": found none (a cycle)" if not roots else
                                                                          f": found {len(roots)}"))
    children: dict[str, list] = {ln: [] for ln in links}
    for j in joints.values():
        children[j.parent].append(j.name)
    seen, stack = set(), [roots[0]]
    while stack:
        ln = stack.pop()
        seen.add(ln)
        stack += [joints[j].child for j in children[ln]]
    lost = [ln for ln in links if ln not in seen]
    if lost:
        raise ModelValidationError(f"{f}: link {lost[0]!r}", None, "", "is not reachable from the root (a cycle)")
    moving: set = set()
    stack = [(roots[0], False)]
    while stack:
        ln, mv = stack.pop()
        if mv:
            moving.add(ln)
        stack += [(joints[j].child, mv or joints[j].type in ACTUATED) for j in children[ln]]
    for el in elems:
        where = f"{f}: joint {el.get('name')!r}"
        for o in el.findall("origin"):
            _numbers(o, "xyz", 3, f"{where}.origin", "0 0 0")
            _numbers(o, "rpy", 3, f"{where}.origin", "0 0 0")
        if joints[el.get("name")].type in ACTUATED:
            for a in el.findall("axis"):
                if not np.linalg.norm(_numbers(a, "xyz", 3, f"{where}.axis", "1 0 0")) > 0:
                    raise ModelValidationError(f"{where}.axis", None, "", "must be a non-zero vector")
    massless = []
    for link in root.findall("link"):
        name = link.get("name")
        inertial = link.find("inertial")
        if inertial is None:
            massless.append(name)
            continue
        if name in moving:
            if _check_inertial(inertial, f"{f}: link {name!r}.inertial") == 0.0:
                massless.append(name)
    return UrdfTree(f, links, joints, roots[0], children, massless)


def _check_limit(lim, jtype: str, where: str) -> None:
    """A joint's ``<limit>``: ``effort`` and ``velocity`` given (URDF; Pinocchio's reader fails without them),
    finite numbers (``lower``/``upper`` default 0), ``effort`` and ``velocity`` >= 0 and, on a revolute or
    prismatic joint, ``lower <= upper`` (a continuous joint's position limits are ignored)."""
    missing = [k for k in ("effort", "velocity") if lim.get(k) is None]
    if missing:
        raise ModelValidationError(where, None, "", f"missing attribute {missing[0]!r}: a joint's <limit> needs "
                                   "effort and velocity (URDF)")
    vals = {k: float(_numbers(lim, k, 1, where, "0")[0]) for k in ("lower", "upper", "effort", "velocity")}
    unit = "m" if jtype == "prismatic" else "rad"
    for k, u in (("effort", "N" if jtype == "prismatic" else "N m"), ("velocity", f"{unit}/s")):
        if vals[k] < 0:
            raise ModelValidationError(f"{where}.{k}", vals[k], u, "must be non-negative")
    if jtype != "continuous" and vals["lower"] > vals["upper"]:
        raise ModelValidationError(f"{where}.lower", vals["lower"], unit, f"must not exceed upper = "
                                   f"{vals['upper']:g} {unit}")


def _check_inertial(inertial, where: str) -> float:
    for o in inertial.findall("origin"):
        _numbers(o, "xyz", 3, f"{where}.origin", "0 0 0")
        _numbers(o, "rpy", 3, f"{where}.origin", "0 0 0")
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise ModelValidationError(f"{where}.mass", None, "kg", "missing <mass value=...>")
    m = float(_numbers(mass_el, "value", 1, f"{where}.mass")[0])
    if not m >= 0:
        raise ModelValidationError(f"{where}.mass", m, "kg", "must be positive (or 0: a massless link)")
    if m > MAX_LINK_MASS:
        raise ModelValidationError(f"{where}.mass", m, "kg", f"at most {MAX_LINK_MASS:g} kg (a link of a robot arm)")
    el = inertial.find("inertia")
    if el is None:
        if m > 0:
            raise ModelValidationError(f"{where}.inertia", None, "kg*m^2", "missing <inertia ixx=... izz=...>")
        return m
    ixx, ixy, ixz, iyy, iyz, izz = (float(_numbers(el, k, 1, f"{where}.inertia", "0")[0])
                                    for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
    I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    if np.abs(I).max() > MAX_LINK_INERTIA:
        raise ModelValidationError(f"{where}.inertia", float(np.abs(I).max()), "kg*m^2",
                                   f"entries at most {MAX_LINK_INERTIA:g} kg*m^2 in magnitude")
    eig = np.linalg.eigvalsh(I)
    scale = max(abs(eig).max(), 1e-300)
    if eig.min() < -max(1e-9 * scale, 1e-15):
        raise ModelValidationError(f"{where}.inertia", [float(e) for e in eig], "kg*m^2",
                                   "must be positive semi-definite (principal moments >= 0)")
    if m > 0 and eig[0] + eig[1] < eig[2] * (1 - 1e-6) - 1e-12:
        raise ModelValidationError(f"{where}.inertia", [float(e) for e in eig], "kg*m^2",
                                   "principal moments violate the triangle inequality I1 + I2 >= I3")
    return m


def check_mjcf_inertials(root, path: str) -> None:
    """Every ``<inertial>`` of an MJCF file (Pinocchio's reader takes a negative mass or a NaN inertia as it
    is): ``mass`` finite in ``[0, MAX_LINK_MASS]``, ``pos`` (3) / ``quat`` (4) finite, ``diaginertia`` (3) or
    ``fullinertia`` (6: xx yy zz xy xz yz) finite, entries at most ``MAX_LINK_INERTIA``, positive
    semi-definite and, with mass, the triangle inequality of the principal moments. Errors name the body."""
    for body in root.iter("body"):
        for inertial in body.findall("inertial"):
            where = f"{path}: body {body.get('name', '?')!r}.inertial"
            m = float(_numbers(inertial, "mass", 1, f"{where}.mass")[0])
            if not m >= 0:
                raise ModelValidationError(f"{where}.mass", m, "kg", "must be positive (or 0: a massless body)")
            if m > MAX_LINK_MASS:
                raise ModelValidationError(f"{where}.mass", m, "kg", f"at most {MAX_LINK_MASS:g} kg (a link of a "
                                           "robot arm)")
            _numbers(inertial, "pos", 3, f"{where}.pos", "0 0 0")
            if inertial.get("quat") is not None:
                _numbers(inertial, "quat", 4, f"{where}.quat")
            if inertial.get("fullinertia") is not None:
                xx, yy, zz, xy, xz, yz = _numbers(inertial, "fullinertia", 6, f"{where}.fullinertia")
            else:
                xx, yy, zz = _numbers(inertial, "diaginertia", 3, f"{where}.diaginertia", "0 0 0")
                xy = xz = yz = 0.0
            I = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=float)
            if np.abs(I).max() > MAX_LINK_INERTIA:
                raise ModelValidationError(f"{where}.inertia", float(np.abs(I).max()), "kg*m^2",
                                           f"entries at most {MAX_LINK_INERTIA:g} kg*m^2 in magnitude")
            eig = np.linalg.eigvalsh(I)
            if eig.min() < -max(1e-9 * max(abs(eig).max(), 1e-300), 1e-15):
                raise ModelValidationError(f"{where}.inertia", [float(e) for e in eig], "kg*m^2",
                                           "must be positive semi-definite (principal moments >= 0)")
            if m > 0 and eig[0] + eig[1] < eig[2] * (1 - 1e-6) - 1e-12:
                raise ModelValidationError(f"{where}.inertia", [float(e) for e in eig], "kg*m^2",
                                           "principal moments violate the triangle inequality I1 + I2 >= I3")


def main_chain(tree: UrdfTree, payload_link: str | None = None) -> tuple[list[str], str]:
    """``(actuated joints of the main chain in order, payload link)`` (module docstring)."""
    if payload_link is not None:
        if payload_link not in tree.links:
            raise ModelValidationError("payload_link", repr(payload_link), "", f"names no link of {tree.path}")
        parent = {j.child: j.name for j in tree.joints.values()}
        path, ln = [], payload_link
        while ln in parent:
            path.append(parent[ln])
            ln = tree.joints[parent[ln]].parent
        chain = [j for j in reversed(path) if tree.joints[j].type in ACTUATED]
        return chain, payload_link
    chain, link = _longest(tree, exclude=True)
    if not chain:  # the whole robot is a finger (or a gripper): no branch to exclude
        chain, link = _longest(tree, exclude=False)
    return chain, link


def _longest(tree: UrdfTree, exclude: bool):
    best = None  # (actuated, depth, -order) -> (chain, link)
    order = {ln: i for i, ln in enumerate(tree.links)}
    stack = [(tree.root, [], 0)]
    while stack:
        ln, chain, depth = stack.pop()
        key = (len(chain), depth, -order[ln])
        if best is None or key > best[0]:
            best = (key, chain, ln)
        for jn in tree.children[ln]:
            j = tree.joints[jn]
            # an actuated joint is judged by its name, a fixed one by its child link's (so100's wrist-roll
            # body is called "gripper": its joint is on the chain, the jaw joint "gripper" is not)
            if exclude and FINGER_PATTERN.search(jn if j.type in ACTUATED else j.child):
                continue
            act = j.type in ACTUATED and not j.mimic
            stack.append((j.child, chain + [jn] if act else chain, depth + 1))
    return list(best[1]), best[2]

"""Read a URDF serial chain into the chain model's joints (the second reader beside DH tables).

A URDF is untrusted input, read with the standard library's expat parser set up so that nothing
but plain elements and attributes gets through:

* any ``<!DOCTYPE ...>`` is refused the moment it starts (URDF uses no DTD), so no entity is ever
  declared, let alone expanded: a "billion laughs" file fails in microseconds, and external
  entities (``SYSTEM "file:///..."``) can neither be read nor fetched; parameter-entity parsing is
  off and an entity declaration or external reference, should one slip past, is refused too;
* files are at most :data:`MAX_URDF_BYTES`, must be regular files and hold at most
  :data:`MAX_ELEMENTS` tags (counted before parsing); only elements up to the depth URDF needs
  (``robot/joint/origin``) are kept;
* mesh files, ``package://`` URIs and everything else a URDF points to are never opened;
* ``.xacro`` files (and ``xacro:`` elements) are refused: xacro evaluates expressions, run the
  ``xacro`` tool first.

The file must be UTF-8: an XML declaration naming any other encoding is refused (expat would
look the name up, or refuse multi-byte encodings, with an exception of its own). Number lists are
split on XML whitespace only (space, tab, CR, LF), so a non-breaking space or U+2028 inside a
list is a malformed number, not a separator.

Numbers stay exactly as written: ``"1.57079632679"`` is the rational 157079632679/10^11, not
``pi/2``, and ``"0.2025"`` is 81/400. A number that is not zero but smaller in magnitude than the
smallest normal double (2.2e-308, ``1e-400``) is refused: as written it is an exact rational no
double can hold, and read as a double it would silently be 0. Link and joint names must be
printable (no newline, U+2028, U+0085 or other control or separator characters): the manifest
records them and its reader refuses anything else. Work is bounded before it starts: the movable
joints of the chosen chain are counted before any transform is built, "did you mean" hints look
at most :data:`MAX_SUGGEST` names, and the fixed joints between two movable ones are folded into
one transform whose entries stay of bounded size (:func:`~.transforms.compact`), so folding is
linear in the chain. Every problem is a one-line
:class:`~fpik_codegen.errors.SpecError` naming the file, the line and element, and the problem.

The chain from ``base`` to ``tip`` becomes the model's joints: each revolute, continuous
(unlimited revolute) or prismatic joint is one q, in order from base to tip, with ``before`` =
the fixed joints folded since the previous movable joint, then its ``<origin>`` (``xyz``, then
``Rz(yaw) Ry(pitch) Rx(roll)``), and ``after`` = identity; the motion is about/along the
normalised ``<axis>`` (default ``1 0 0``) in the joint's (= child link's) frame. Fixed joints after
the last movable joint form ``tip_transform`` (the tip link in frame n), which the loader puts in
front of the arm file's tool transform.
"""

from __future__ import annotations

import difflib
import re
import xml.parsers.expat as expat
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import sympy

from fpik_codegen.errors import SpecError, quote
from fpik_codegen.spec.arm import ArmSpec, Joint, JointType, Point
from fpik_codegen.spec.fields import as_mapping, check_keys
from fpik_codegen.spec.loader import MAX_JOINTS, parse_arm
from fpik_codegen.spec.names import (
    ARM_NAME,
    ARM_NAME_SHAPE,
    IDENTIFIER,
    check_identifier,
    check_name,
)
from fpik_codegen.spec.numbers import below_normal
from fpik_codegen.spec.transforms import (
    IDENTITY,
    Matrix,
    Vector3,
    apply,
    compact,
    multiply,
    xyz_rpy,
)

MAX_URDF_BYTES = 8 * 1024 * 1024
"""Largest URDF read [bytes]; real arms are 10-200 kB, humanoids with everything about 1 MB."""
MAX_ELEMENTS = 100_000
"""Most tags (``<``) in a URDF, counted before parsing: a 200-link arm with visuals, collisions and
inertials has about 3,000; parsing 100,000 elements takes about half a second."""
MAX_NAME_LENGTH = 256
"""Longest link or joint name accepted [characters]."""
MAX_NUMBER_LENGTH = 64
"""Longest number accepted [characters]; exponents have at most three digits."""
MAX_IDENTIFIER_LENGTH = 64
"""Longest identifier the loader accepts (its ``IDENTIFIER`` pattern)."""
MAX_LISTED = 12
"""At most this many link names are listed in one error message."""
MAX_SUGGEST = 2000
"""A "did you mean" hint compares with at most this many names (difflib is quadratic per name)."""

#: URDF joint types: movable ones map to the model's joint types, the rest must stay off the chain.
MOVABLE = {
    "revolute": JointType.REVOLUTE,
    "continuous": JointType.REVOLUTE,
    "prismatic": JointType.PRISMATIC,
}
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
URDF_SECTION_KEYS = ("file", "base", "tip")
XACRO_HINT = "expand it first, e.g. `xacro robot.urdf.xacro > robot.urdf`"

_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]{1,3})?")
_NOT_IDENTIFIER_CHAR = re.compile(r"[^A-Za-z0-9_]")
_NOT_ARM_NAME_CHAR = re.compile(r"[^a-z0-9]+")
#: XML's whitespace (its S production): what separates the numbers of a list.
_XML_SPACE = re.compile(r"[ \t\r\n]+")
#: The encoding of an XML declaration (at the very start of the document).
_DECLARED_ENCODING = re.compile(
    rb"<\?xml[ \t\r\n]+version[ \t\r\n]*=[ \t\r\n]*[\"'][^\"']*[\"']"
    rb"[ \t\r\n]+encoding[ \t\r\n]*=[ \t\r\n]*[\"']([^\"']*)[\"']"
)
_UTF8_NAMES = ("utf-8", "utf8", "us-ascii", "ascii")  # ASCII is UTF-8
_ZERO3 = (sympy.Integer(0), sympy.Integer(0), sympy.Integer(0))
#: Deepest element kept: robot (1) / joint (2) / origin (3). Deeper ones are only checked for xacro.
_KEPT_DEPTH = 3


# -- XML -------------------------------------------------------------------------------------------


@dataclass
class Element:
    """An XML element as far as a URDF needs it: tag, attributes, line, kept children."""

    tag: str
    attrs: dict[str, str]
    line: int
    children: list[Element] = field(default_factory=list)

    def all(self, tag: str) -> list[Element]:
        return [child for child in self.children if child.tag == tag]


class _Refused(Exception):
    """Raised inside an expat handler to stop parsing at once."""

    def __init__(self, line: int, message: str) -> None:
        super().__init__(message)
        self.line = line
        self.message = message


def _check_encoding(data: bytes, source: str) -> None:
    """``data`` is UTF-8 (with or without a BOM) and declares no other encoding."""
    body = data[3:] if data.startswith(b"\xef\xbb\xbf") else data
    declared = _DECLARED_ENCODING.match(body)
    if declared is not None:
        name = declared.group(1).decode("ascii", errors="replace")
        if name.lower() not in _UTF8_NAMES:
            raise SpecError(
                "line 1",
                f"the XML declaration names the encoding {quote(name)}; a URDF is read as UTF-8 "
                'only (convert it, e.g. `iconv -t UTF-8`, and declare encoding="UTF-8")',
                source,
            )
    try:
        body.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = body.count(b"\n", 0, exc.start) + 1
        raise SpecError(
            f"line {line}", "not UTF-8 text (a URDF is read as UTF-8 only)", source
        ) from None


def parse_xml(data: bytes, source: str) -> Element:
    """The root element of ``data``: UTF-8, no DTD, no entities, no external references, no
    xacro."""
    _check_encoding(data, source)
    parser = expat.ParserCreate()  # no namespace processing: a xacro tag stays "xacro:macro"
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []
    depth = 0

    def refuse(message: str) -> None:
        raise _Refused(parser.CurrentLineNumber, message)

    def doctype(name: str, system_id: str | None, public_id: str | None, subset: bool) -> None:
        refuse("DOCTYPE declarations are not allowed in a URDF (entities are never expanded)")

    def entity(*_: object) -> None:
        refuse("entity declarations are not allowed in a URDF")

    def external(*_: object) -> int:
        refuse("external entity references are not allowed in a URDF")
        return 0

    def start(tag: str, attrs: dict[str, str]) -> None:
        nonlocal depth
        depth += 1
        if tag.startswith("xacro:"):
            refuse(f"unexpanded xacro element <{tag}>; {XACRO_HINT}")
        if depth > _KEPT_DEPTH:
            return
        element = Element(tag, attrs, parser.CurrentLineNumber)
        if stack:
            stack[-1].children.append(element)
        else:
            roots.append(element)
        stack.append(element)

    def end(tag: str) -> None:
        nonlocal depth
        if depth <= _KEPT_DEPTH:
            stack.pop()
        depth -= 1

    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    parser.NotationDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except _Refused as exc:
        raise SpecError(f"line {exc.line}", exc.message, source) from None
    except expat.ExpatError as exc:
        problem = expat.ErrorString(exc.code)
        raise SpecError(f"line {exc.lineno}", f"not well-formed XML: {problem}", source) from None
    except (LookupError, ValueError) as exc:  # an encoding expat cannot use; a last guard
        raise SpecError("", f"cannot read the XML ({exc})", source) from None
    if not roots:
        raise SpecError("", "no XML element found", source)
    return roots[0]


# -- the robot's tree ------------------------------------------------------------------------------


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    element: Element

    @property
    def where(self) -> str:
        return f"line {self.element.line}: joint {self.name!r}"


@dataclass(frozen=True)
class Robot:
    """A URDF's kinematic tree, checked: unique names, known links, one parent per link, no
    cycle."""

    name: str
    source: str  #: the file, for error messages
    links: tuple[str, ...]  #: in document order
    joints: tuple[UrdfJoint, ...]
    parent: Mapping[str, UrdfJoint]  #: child link -> the joint above it
    children: Mapping[str, tuple[UrdfJoint, ...]]  #: link -> the joints below it

    def error(self, where: str, message: str) -> SpecError:
        return SpecError(where, message, self.source)


def read_robot(path: str | Path) -> Robot:
    """Read and check the URDF at ``path`` (never a ``.xacro``; at most MAX_URDF_BYTES)."""
    path = Path(path)
    source = str(path)
    if path.name.lower().endswith(".xacro"):
        raise SpecError(
            "", f"xacro files are not read (xacro evaluates code); {XACRO_HINT}", source
        )
    try:
        if not path.exists():
            raise SpecError("", "file not found", source)
        if path.is_dir():
            raise SpecError("", "is a directory, expected a URDF file", source)
        if not path.is_file():
            raise SpecError("", "not a regular file", source)
        with path.open("rb") as stream:
            data = stream.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise SpecError("", f"cannot read file ({exc.strerror})", source) from None
    if len(data) > MAX_URDF_BYTES:
        raise SpecError("", f"larger than {MAX_URDF_BYTES // (1024 * 1024)} MiB", source)
    return parse_robot(data, source)


def parse_robot(data: bytes, source: str) -> Robot:
    """Parse URDF text (bytes) and check its tree."""
    tags = data.count(b"<")
    if tags > MAX_ELEMENTS:
        raise SpecError(
            "", f"more than {MAX_ELEMENTS} elements ({tags} tags), not a robot arm's URDF", source
        )
    root = parse_xml(data, source)
    if root.tag != "robot":
        raise SpecError(
            f"line {root.line}", f"root element is <{root.tag}>, expected <robot>", source
        )

    def fail(where: str, message: str) -> SpecError:
        return SpecError(where, message, source)

    links: dict[str, Element] = {}
    for element in root.all("link"):
        name = _element_name(element, "link", source)
        if name in links:
            raise fail(
                f"line {element.line}: link {name!r}",
                f"duplicate link name (also line {links[name].line})",
            )
        links[name] = element
    if not links:
        raise fail(f"line {root.line}", "the robot has no <link>")

    joints: dict[str, UrdfJoint] = {}
    parent: dict[str, UrdfJoint] = {}
    for element in root.all("joint"):
        name = _element_name(element, "joint", source)
        where = f"line {element.line}: joint {name!r}"
        if name in joints:
            first = joints[name].element.line
            raise fail(where, f"duplicate joint name (also line {first})")
        kind = element.attrs.get("type")
        if kind is None:
            raise fail(where, "missing attribute type")
        if kind not in JOINT_TYPES:
            close = difflib.get_close_matches(kind, JOINT_TYPES, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise fail(where, f"unknown type {kind!r}{hint}; URDF has {', '.join(JOINT_TYPES)}")
        ends = []
        for tag in ("parent", "child"):
            found = element.all(tag)
            if len(found) != 1:
                raise fail(where, f"expected one <{tag} link=...>, found {len(found)}")
            link = found[0].attrs.get("link")
            if link is None:
                raise fail(
                    f"line {found[0].line}: joint {name!r} <{tag}>", "missing attribute link"
                )
            if link not in links:
                raise fail(
                    f"line {found[0].line}: joint {name!r} <{tag}>",
                    f"unknown link {link!r}{_did_you_mean(link, links)}",
                )
            ends.append(link)
        joint = UrdfJoint(name, kind, ends[0], ends[1], element)
        if joint.parent == joint.child:
            raise fail(where, f"joint connects link {joint.child!r} to itself (a cycle)")
        if joint.child in parent:
            other = parent[joint.child]
            raise fail(
                where,
                f"link {joint.child!r} has two parents: joint {other.name!r} "
                f"(line {other.element.line}) and this one; a URDF is a tree",
            )
        parent[joint.child] = joint
        joints[name] = joint

    _check_acyclic(links, parent, source)
    children: dict[str, list[UrdfJoint]] = {name: [] for name in links}
    for joint in joints.values():
        children[joint.parent].append(joint)
    return Robot(
        name=root.attrs.get("name", ""),
        source=source,
        links=tuple(links),
        joints=tuple(joints.values()),
        parent=parent,
        children={name: tuple(below) for name, below in children.items()},
    )


def _element_name(element: Element, what: str, source: str) -> str:
    name = element.attrs.get("name")
    if name is None or not name:
        raise SpecError(f"line {element.line}: <{what}>", "missing attribute name", source)
    if len(name) > MAX_NAME_LENGTH:
        raise SpecError(
            f"line {element.line}: <{what}>",
            f"name longer than {MAX_NAME_LENGTH} characters",
            source,
        )
    if not name.isprintable():
        raise SpecError(
            f"line {element.line}: <{what}>",
            f"name {quote(name)} contains a control character or a line break (the "
            "generated manifest and code record names as printable text)",
            source,
        )
    return name


def _check_acyclic(
    links: Mapping[str, Element], parent: Mapping[str, UrdfJoint], source: str
) -> None:
    """Every link must reach a root by going up: with one parent per link, anything else is a
    cycle."""
    done: set[str] = set()
    for start in links:
        walk: list[str] = []
        seen: set[str] = set()
        link = start
        while link not in done and link in parent:
            if link in seen:
                loop = walk[walk.index(link) :] + [link]
                joint = parent[link]
                raise SpecError(
                    f"line {joint.element.line}: joint {joint.name!r}",
                    f"the joints form a cycle: {' <- '.join(repr(x) for x in loop)}",
                    source,
                )
            seen.add(link)
            walk.append(link)
            link = parent[link].parent
        done.update(walk)
        done.add(link)


def _did_you_mean(name: str, known: Mapping[str, object] | tuple[str, ...]) -> str:
    if len(known) > MAX_SUGGEST or len(name) > MAX_NAME_LENGTH:
        return ""
    close = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _listing(names: list[str]) -> str:
    shown = ", ".join(repr(n) for n in names[:MAX_LISTED])
    more = len(names) - MAX_LISTED
    return shown + (f" and {more} more" if more > 0 else "")


# -- numbers ---------------------------------------------------------------------------------------


def exact_decimal(text: str, where: str, source: str) -> sympy.Rational:
    """A number exactly as written: ``"1.57079632679"`` -> 157079632679/100000000000."""
    text = text.strip()
    if len(text) > MAX_NUMBER_LENGTH or not _NUMBER.fullmatch(text):
        raise SpecError(where, f"malformed number {text[:MAX_NUMBER_LENGTH]!r}", source)
    value = Fraction(text)
    try:
        float(value)
    except OverflowError:
        raise SpecError(where, f"number {text!r} is too large", source) from None
    if below_normal(value):
        raise SpecError(
            where,
            f"number {text!r} is not zero but smaller than the smallest double (2.2e-308): "
            "write 0 if it means zero",
            source,
        )
    return sympy.Rational(value.numerator, value.denominator)


def _triple(element: Element, attr: str, default: Vector3, where: str, source: str) -> Vector3:
    text = element.attrs.get(attr)
    if text is None:
        return default
    here = f"{where} <{element.tag} {attr}>"
    parts = [part for part in _XML_SPACE.split(text) if part]
    if len(parts) != 3:
        raise SpecError(here, f"expected 3 numbers, got {text[:80]!r}", source)
    x, y, z = (exact_decimal(p, here, source) for p in parts)
    return (x, y, z)


def _one(joint: UrdfJoint, tag: str, source: str) -> Element | None:
    found = joint.element.all(tag)
    if len(found) > 1:
        raise SpecError(
            joint.where, f"more than one <{tag}> (lines {found[0].line}, {found[1].line})", source
        )
    return found[0] if found else None


def origin_transform(joint: UrdfJoint, source: str) -> Matrix:
    """The joint's ``<origin xyz rpy>`` (identity when absent), exact."""
    origin = _one(joint, "origin", source)
    if origin is None:
        return IDENTITY
    xyz = _triple(origin, "xyz", _ZERO3, joint.where, source)
    rpy = _triple(origin, "rpy", _ZERO3, joint.where, source)
    return xyz_rpy(xyz, rpy)


def unit_axis(joint: UrdfJoint, source: str) -> Vector3:
    """The joint's ``<axis xyz>`` normalised exactly (default ``1 0 0``); zero is an error."""
    axis = _one(joint, "axis", source)
    one, zero = sympy.Integer(1), sympy.Integer(0)
    if axis is None:
        return (one, zero, zero)
    x, y, z = _triple(axis, "xyz", (one, zero, zero), joint.where, source)
    norm2 = x * x + y * y + z * z
    if norm2 == 0:
        raise SpecError(f"{joint.where} <axis xyz>", f"zero axis on a {joint.type} joint", source)
    if norm2 == 1:
        return (x, y, z)
    norm = sympy.sqrt(norm2)
    return (x / norm, y / norm, z / norm)


def joint_limits(joint: UrdfJoint, source: str) -> tuple[float, float] | None:
    """``<limit lower upper>`` of a revolute or prismatic joint (required, as URDF says; missing
    attributes are 0); None for a continuous joint (any ``<limit>`` it has is about effort and
    velocity)."""
    if joint.type == "continuous":
        return None
    limit = _one(joint, "limit", source)
    if limit is None:
        raise SpecError(
            joint.where,
            f"a {joint.type} joint needs <limit lower=... upper=...> (URDF requires it); "
            "use type continuous for an unlimited revolute joint",
            source,
        )
    here = f"{joint.where} <limit>"
    values = []
    for attr in ("lower", "upper"):
        text = limit.attrs.get(attr, "0")
        values.append(float(exact_decimal(text, f"{joint.where} <limit {attr}>", source)))
    lower, upper = values
    if not lower < upper:
        raise SpecError(
            here,
            f"lower limit {lower:g} must be below upper limit {upper:g} (a missing attribute is 0)",
            source,
        )
    return (lower, upper)


# -- names -----------------------------------------------------------------------------------------


def joint_identifier(name: str) -> str:
    """The variable name of a URDF joint in generated code.

    Rule: every character outside ``[A-Za-z0-9_]`` becomes ``_``; if the result does not start
    with a letter, or is a name the arm-file loader refuses for a joint (a Python or C keyword, a
    name the generated code or ``<math.h>`` uses, ``x0``-like temporaries), ``q_`` is put in
    front. So ``lbr_iiwa_joint_1`` stays, ``arm-1.joint`` -> ``arm_1_joint``, ``1`` -> ``q_1``,
    ``for`` -> ``q_for``, ``x0`` -> ``q_x0``.
    """
    candidate = _NOT_IDENTIFIER_CHAR.sub("_", name)
    letter = candidate[:1].isascii() and candidate[:1].isalpha()
    if not letter or (len(candidate) <= MAX_IDENTIFIER_LENGTH and not _accepted(candidate)):
        candidate = "q_" + candidate
    return candidate


def _accepted(candidate: str) -> bool:
    try:
        check_identifier(candidate, "", IDENTIFIER, "")
    except SpecError:
        return False
    return True


def arm_name(robot_name: str, fallback: str = "") -> str:
    """A valid arm name from a URDF's ``<robot name>`` (or ``fallback``, e.g. the file's stem, if
    it has none).

    Rule: lower case; every run of characters outside ``[a-z0-9]`` becomes one ``_``, and
    ``_`` at either end is dropped (an arm name is lower-case words joined by single
    underscores, :data:`~.names.WORDS`); ``arm_`` in front if it does not start with a letter
    (``arm`` if nothing is left); at most 64 characters, cut at a word. ``lbr_iiwa`` stays,
    ``UF_ROBOT`` -> ``uf_robot``, ``KUKA  LBR-iiwa`` -> ``kuka_lbr_iiwa``, ``6dof`` ->
    ``arm_6dof``, ``\u00e9\u00e9`` -> ``arm``.
    """
    name = _NOT_ARM_NAME_CHAR.sub("_", (robot_name or fallback).lower()).strip("_")
    if not name:
        return "arm"
    if not ("a" <= name[0] <= "z"):
        name = "arm_" + name
    return name[:64].rstrip("_")


# -- the chain -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class UrdfChain:
    """The serial chain base -> tip of a URDF, as the chain model's pieces."""

    robot: str  #: ``<robot name>``
    source: str  #: the URDF file
    base: str
    tip: str
    joints: tuple[Joint, ...]
    tip_transform: Matrix  #: the tip link in frame n (fixed joints after the last movable one)
    frame_names: tuple[str, ...]  #: frames 0..n: the base link, then each movable joint's child
    links: Mapping[str, tuple[int, Matrix]]  #: every link of the chain -> (frame, frame -> link)
    all_links: frozenset[str]

    def resolve(self, link: str, path: str) -> tuple[int, Matrix]:
        """A point's ``frame:`` given as a link name -> (frame 0..n, frame -> link transform)."""
        if link in self.links:
            return self.links[link]
        if link in self.all_links:
            raise SpecError(
                path,
                f"link {link!r} is not on the chain {self.base!r} -> {self.tip!r} "
                f"(the chain's links: {_listing(list(self.links))})",
            )
        raise SpecError(
            path,
            f"expected a frame 0..{len(self.joints)}, 'tool' or a link of the chain, got "
            f"{link!r}{_did_you_mean(link, tuple(self.links))}",
        )

    def point(self, name: str, link: str, offset: Vector3, path: str) -> Point:
        """A point on ``link`` (at ``offset`` in that link's frame) as a point on a frame 0..n."""
        frame, transform = self.resolve(link, path)
        moved = apply(transform, sympy.Matrix(offset))
        return Point(name, frame, (moved[0], moved[1], moved[2]))


def read_chain(
    path: str | Path,
    base: str | None = None,
    tip: str | None = None,
    labels: tuple[str, str] = ("--base", "--tip"),
) -> UrdfChain:
    """The chain ``base`` -> ``tip`` of the URDF at ``path`` (defaults: the root link, the single
    leaf below the base). ``labels`` name the base and tip settings in error messages."""
    return build_chain(read_robot(path), base, tip, labels)


def build_chain(
    robot: Robot, base: str | None, tip: str | None, labels: tuple[str, str] = ("--base", "--tip")
) -> UrdfChain:
    base_label, tip_label = labels
    base = _choose_base(robot, base, base_label)
    tip = _choose_tip(robot, base, tip, base_label, tip_label)
    path = _path(robot, base, tip, tip_label)
    source = robot.source
    movable = sum(1 for joint in path if joint.type in MOVABLE)
    if movable > MAX_JOINTS:  # counted before any transform is built
        raise robot.error(
            tip_label, f"at most {MAX_JOINTS} movable joints are supported, got {movable}"
        )

    joints: list[Joint] = []
    identifiers: dict[str, UrdfJoint] = {}
    pending = IDENTITY  # fixed joints since the last movable joint's frame
    links: dict[str, tuple[int, Matrix]] = {base: (0, IDENTITY)}
    frames = [base]
    for joint in path:
        if joint.type in ("floating", "planar"):
            raise robot.error(
                joint.where,
                f"a {joint.type} joint in the chain {base!r} -> {tip!r} is not supported "
                "(only revolute, continuous, prismatic and fixed joints)",
            )
        origin = origin_transform(joint, source)
        if joint.type == "fixed":
            pending = compact(multiply(pending, origin))
            links[joint.child] = (len(joints), pending)
            continue
        if _one(joint, "mimic", source) is not None:
            raise robot.error(
                joint.where,
                f"<mimic> joint in the chain {base!r} -> {tip!r} is not supported (its value "
                "follows another joint's); choose a chain without it",
            )
        identifier = joint_identifier(joint.name)
        if identifier in identifiers:
            other = identifiers[identifier]
            raise robot.error(
                joint.where,
                f"joints {other.name!r} (line {other.element.line}) and {joint.name!r} both "
                f"become the identifier {identifier!r}; rename one",
            )
        try:
            check_identifier(identifier, "", IDENTIFIER, "[A-Za-z][A-Za-z0-9_]*")
        except SpecError as exc:
            problem = f"cannot be an identifier in generated code: {exc.message}"
            raise robot.error(joint.where, problem) from None
        identifiers[identifier] = joint
        joints.append(
            Joint(
                name=joint.name,
                identifier=identifier,
                type=MOVABLE[joint.type],
                axis=unit_axis(joint, source),
                before=compact(multiply(pending, origin)),
                after=IDENTITY,
                offset=sympy.Integer(0),
                limits=joint_limits(joint, source),
            )
        )
        pending = IDENTITY
        links[joint.child] = (len(joints), IDENTITY)
        frames.append(joint.child)
    if not joints:
        raise robot.error(
            tip_label, f"no movable joint between {base!r} and {tip!r}: nothing to generate"
        )
    if len(joints) > MAX_JOINTS:
        raise robot.error(
            tip_label, f"at most {MAX_JOINTS} movable joints are supported, got {len(joints)}"
        )
    return UrdfChain(
        robot=robot.name,
        source=source,
        base=base,
        tip=tip,
        joints=tuple(joints),
        tip_transform=pending,
        frame_names=tuple(frames),
        links=links,
        all_links=frozenset(robot.links),
    )


def _choose_base(robot: Robot, base: str | None, label: str) -> str:
    if base is not None:
        if base not in robot.children:
            raise robot.error(label, f"unknown link {base!r}{_did_you_mean(base, robot.links)}")
        return base
    roots = [link for link in robot.links if link not in robot.parent]
    if len(roots) > 1:
        raise robot.error(
            label,
            f"the URDF has {len(roots)} root links: {_listing(roots)}; choose one with {label}",
        )
    return roots[0]


def _choose_tip(robot: Robot, base: str, tip: str | None, base_label: str, tip_label: str) -> str:
    if tip is not None:
        if tip not in robot.children:
            raise robot.error(tip_label, f"unknown link {tip!r}{_did_you_mean(tip, robot.links)}")
        return tip
    leaves = []
    todo = [base]
    while todo:  # depth first, in document order
        link = todo.pop()
        below = robot.children[link]
        if not below and link != base:
            leaves.append(link)
        todo.extend(j.child for j in reversed(below))
    if not leaves:
        raise robot.error(base_label, f"link {base!r} has no link below it")
    if len(leaves) > 1:
        raise robot.error(
            tip_label,
            f"{len(leaves)} leaf links below {base!r}: {_listing(leaves)}; choose one with "
            f"{tip_label}",
        )
    return leaves[0]


def _path(robot: Robot, base: str, tip: str, tip_label: str) -> list[UrdfJoint]:
    """The joints from ``base`` down to ``tip``."""
    if tip == base:
        raise robot.error(tip_label, f"the tip is the base link {base!r}: nothing moves")
    path: list[UrdfJoint] = []
    link = tip
    while link != base:
        joint = robot.parent.get(link)
        if joint is None:
            above = _is_below(robot, base, tip)
            hint = f" (it is above it: swap {tip!r} and {base!r})" if above else ""
            raise robot.error(tip_label, f"link {tip!r} is not below the base link {base!r}{hint}")
        path.append(joint)
        link = joint.parent
    path.reverse()
    return path


def _is_below(robot: Robot, link: str, ancestor: str) -> bool:
    while link in robot.parent:
        link = robot.parent[link].parent
        if link == ancestor:
            return True
    return False


# -- the arm file's urdf: section ------------------------------------------------------------------


def section_chain(value: object, directory: Path | None) -> UrdfChain:
    """The chain of an arm file's ``urdf: {file: ..., base: ..., tip: ...}`` (``file`` relative
    to ``directory``, the arm file's folder). A problem inside the URDF is reported as
    ``urdf.file: <urdf path>: line ..: ...``."""
    data = as_mapping(value, "urdf", "urdf {file: ROBOT.urdf, base: LINK, tip: LINK}")
    check_keys(data, "urdf", URDF_SECTION_KEYS, required=("file",))
    file = data["file"]
    if not isinstance(file, str) or not file.strip():
        raise SpecError("urdf.file", f"expected a file name, got {file!r}")
    names: dict[str, str | None] = {}
    for key in ("base", "tip"):
        raw = data.get(key)
        if raw is not None and not isinstance(raw, str):
            raise SpecError(f"urdf.{key}", f"expected a link name, got {raw!r}")
        names[key] = raw
    path = Path(file)
    if directory is not None and not path.is_absolute():
        path = directory / path
    labels = ("urdf.base", "urdf.tip")
    try:
        return read_chain(path, names["base"], names["tip"], labels)
    except SpecError as exc:
        if exc.path in labels:
            raise SpecError(exc.path, f"{exc.message} (in {path})") from None
        raise SpecError("urdf.file", exc.format()) from None


def arm_data(chain: UrdfChain, name: str | None) -> dict[str, Any]:
    """The arm description ``fpik-gen ROBOT.urdf`` generates: the chain's tool point and one
    fixed-point solver on it (transposed variant), named ``name`` or after the robot."""
    chosen = name if name is not None else arm_name(chain.robot, Path(chain.source).stem)
    check_name(chosen, "--name", ARM_NAME, ARM_NAME_SHAPE)
    return {"name": chosen, "solvers": {"tool": {"points": ["tool"], "variant": "transposed"}}}


def load_urdf(
    path: str | Path, base: str | None = None, tip: str | None = None, name: str | None = None
) -> ArmSpec:
    """The arm of ``fpik-gen ROBOT.urdf [--base LINK] [--tip LINK] [--name NAME]``: the chain
    ``base`` -> ``tip``, the tool point (the tip link) and one solver on it (:func:`arm_data`)."""
    chain = read_chain(path, base, tip)
    try:
        return parse_arm(arm_data(chain, name), chain=chain)
    except SpecError as exc:
        raise exc.with_source(str(path)) from None

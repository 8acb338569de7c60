"""Reading YAML with bounded work: the arm reader's only entry to PyYAML.

:func:`read_yaml` returns the decoded document (dicts, lists, scalars) or raises a one-line
:class:`~fpik_codegen.errors.SpecError`. It is the first step of the validation layer, so that
nothing later has to guard against the document's size:

- safe tags only (``yaml.SafeLoader``: no tag builds a Python object), duplicate keys refused;
- at most :data:`MAX_CHARS` characters and :data:`MAX_TOKENS` line breaks and flow indicators,
  counted before PyYAML reads anything (so any file is read or refused within about a second),
  nodes nested at most :data:`MAX_DEPTH` deep (PyYAML's
  composer recurses once per level: 10,000 levels would be a RecursionError);
- aliases are counted on the composed node graph *before* anything is constructed: the document
  with every alias expanded may have at most :data:`MAX_NODES` nodes and :data:`MAX_SCALAR_CHARS`
  characters of scalars, so a 700-byte "billion laughs" bomb fails in microseconds instead of
  expanding into gigabytes when a message formats it;
- a scalar is at most :data:`MAX_SCALAR` characters, a number literal at most
  :data:`MAX_NUMBER_CHARS` (Python refuses to convert integers of more than 4300 digits);
- a value PyYAML cannot construct (``2001-13-45`` as a timestamp) and PyYAML's reader errors
  (NUL bytes, control characters) become one-line messages with line and column;
- numbers are YAML 1.2's: a plain decimal integer, or a decimal float with a point or an
  exponent (``1e-3``, ``.5``, ``.inf``). YAML 1.1's other forms are not numbers here: ``1:30``
  (sexagesimal, 90 in YAML 1.1), ``017`` (octal), ``0x1f``, ``0b11``, ``1_000`` stay strings, which
  a numeric field then reads as an expression (``0x1f`` is 31 there, ``017`` and ``1:30`` are
  refused as unparsable), so nothing is silently converted;
- a float literal that is not zero but below the smallest normal double (``1.0e-400``, which
  PyYAML would make 0.0) is refused (:mod:`.numbers`);
- merge keys (``<<: *defaults``) merge as YAML defines them (explicit keys win); duplicate
  explicit keys are refused.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from fpik_codegen.errors import SpecError, quote
from fpik_codegen.spec.numbers import below_normal, literal_below_normal

#: Longest arm file, in characters (the largest example is 1.5 KB; a 32-joint arm with comments
#: about 10 KB).
MAX_CHARS = 1 << 18
#: Most line breaks and flow indicators (``, [ ] { }``) before PyYAML reads anything: PyYAML is
#: pure Python (about 35 us per token here), so this bounds the time a file takes to be read or
#: refused (8,192 tokens: well under a second) whatever it holds.
MAX_TOKENS = 1 << 13
_TOKEN_CHARS = ",[]{}\n"
#: Deepest nesting of mappings and sequences (an arm file needs 4).
MAX_DEPTH = 32
#: Most nodes of the document with every alias expanded (an arm file of 32 joints has ~1,000).
MAX_NODES = 100_000
#: Most characters of all scalars with every alias expanded.
MAX_SCALAR_CHARS = 1 << 22
#: Longest scalar (a key, a name, an expression).
MAX_SCALAR = 10_000
#: Longest number literal (1e308 written out in full has 309 digits).
MAX_NUMBER_CHARS = 400

_NUMBER_TAGS = ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")
_INT_TAG, _FLOAT_TAG = _NUMBER_TAGS
_MERGE_TAG = "tag:yaml.org,2002:merge"
#: YAML 1.2 core schema numbers (no sexagesimal, octal, hex, binary or underscores).
_INT = re.compile(r"[-+]?(?:0|[1-9][0-9]*)\Z")
_FLOAT = re.compile(
    r"[-+]?(?:(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|[0-9]+[eE][-+]?[0-9]+)\Z"
    r"|[-+]?\.(?:inf|Inf|INF)\Z|\.(?:nan|NaN|NAN)\Z"
)


class _Limit(yaml.MarkedYAMLError):
    """A bound of this module exceeded, at a place in the document."""


class BoundedLoader(yaml.SafeLoader):
    """SafeLoader that bounds nesting while composing, refuses duplicate mapping keys and reads
    numbers as YAML 1.2 does."""

    yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag not in _NUMBER_TAGS]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                # types-PyYAML leaves Parser.peek_event unannotated
                mark = self.peek_event().start_mark  # type: ignore[no-untyped-call]
                raise _Limit(None, None, f"nested deeper than {MAX_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_object(self, node: Any, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, OverflowError, TypeError) as exc:  # e.g. a timestamp 2001-13-45
            raise yaml.constructor.ConstructorError(
                None, None, f"cannot read the value {quote(node.value)} ({exc})", node.start_mark
            ) from None


for _first in "-+0123456789.":
    BoundedLoader.add_implicit_resolver(_INT_TAG, _INT, list(_first))
    BoundedLoader.add_implicit_resolver(_FLOAT_TAG, _FLOAT, list(_first))


def _construct_float(loader: BoundedLoader, node: yaml.ScalarNode) -> float:
    value = loader.construct_yaml_float(node)
    text = str(node.value)
    if below_normal(value) or (value == 0.0 and literal_below_normal(text)):
        raise yaml.constructor.ConstructorError(
            None,
            None,
            f"the number {quote(text)} is not zero but smaller than the smallest double "
            "(2.2e-308); write 0 if it means zero",
            node.start_mark,
        )
    return float(value)


BoundedLoader.add_constructor(_FLOAT_TAG, _construct_float)


def _construct_mapping(loader: BoundedLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:  # merged by construct_mapping, explicit keys win
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            duplicate = key in seen
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "mapping key must be a plain value", key_node.start_mark
            ) from None
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {quote(key)}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


BoundedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _check_sizes(root: yaml.Node) -> None:
    """Count nodes and scalar characters of the document with aliases expanded, per distinct node
    (memoised on the node graph, so the count itself never expands anything)."""
    sizes: dict[int, tuple[int, int]] = {}

    def size(node: yaml.Node, depth: int) -> tuple[int, int]:
        known = sizes.get(id(node))
        if known is not None:
            return known
        if depth > MAX_DEPTH + 1:  # only reachable through a recursive alias
            raise _Limit(None, None, "a recursive alias", node.start_mark)
        sizes[id(node)] = (MAX_NODES + 1, 0)  # a cycle counts as too large
        if isinstance(node, yaml.ScalarNode):
            text = node.value
            if len(text) > MAX_SCALAR:
                raise _Limit(
                    None, None, f"a value longer than {MAX_SCALAR} characters", node.start_mark
                )
            if node.tag in _NUMBER_TAGS and len(text) > MAX_NUMBER_CHARS:
                raise _Limit(
                    None,
                    None,
                    f"a number with more than {MAX_NUMBER_CHARS} digits",
                    node.start_mark,
                )
            result = (1, len(text))
        else:
            children = (
                [part for pair in node.value for part in pair]
                if isinstance(node, yaml.MappingNode)
                else list(node.value)
            )
            nodes, chars = 1, 0
            for child in children:
                n, c = size(child, depth + 1)
                nodes += n
                chars += c
                if nodes > MAX_NODES:
                    raise _Limit(
                        None,
                        None,
                        f"more than {MAX_NODES} values with aliases expanded (an alias bomb?)",
                        node.start_mark,
                    )
                if chars > MAX_SCALAR_CHARS:
                    raise _Limit(
                        None,
                        None,
                        f"more than {MAX_SCALAR_CHARS} characters with aliases expanded "
                        "(an alias bomb?)",
                        node.start_mark,
                    )
            result = (nodes, chars)
        sizes[id(node)] = result
        return result

    size(root, 0)


def _where(mark: Any) -> str:
    return f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


def _reader_position(text: str, position: int) -> str:
    line = text.count("\n", 0, position) + 1
    column = position - (text.rfind("\n", 0, position) + 1) + 1
    return f" at line {line}, column {column}"


def read_yaml(text: str) -> Any:
    """The document in ``text`` (None if it holds none), read within this module's bounds."""
    if len(text) > MAX_CHARS:
        raise SpecError("", f"longer than {MAX_CHARS // 1024} Ki characters, not an arm file")
    tokens = sum(text.count(char) for char in _TOKEN_CHARS)
    if tokens > MAX_TOKENS:
        raise SpecError(
            "",
            f"more than {MAX_TOKENS} lines and flow items (, [ ] {{ }}): {tokens}, not an arm "
            "file (an arm of 32 joints has about 1,000)",
        )
    loader = None
    try:
        loader = BoundedLoader(text)  # the reader checks the characters here already
        root = loader.get_single_node()
        if root is None:
            return None
        _check_sizes(root)
        return loader.construct_document(root)
    except yaml.reader.ReaderError as exc:
        where = _reader_position(text, exc.position)
        character = chr(exc.character) if isinstance(exc.character, int) else exc.character
        raise SpecError(
            "", f"not valid YAML{where}: the character {quote(character)} is not allowed"
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        raise SpecError("", f"not valid YAML{_where(mark)}: {problem}") from None
    except yaml.YAMLError as exc:
        raise SpecError("", f"not valid YAML: {exc}") from None
    except RecursionError:  # not reachable within MAX_DEPTH; a last guard
        raise SpecError("", "not valid YAML: nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()

"""Reading YAML with bounded work: the arm reader's only entry to PyYAML.

:func:`read_yaml` returns the decoded document (dicts, lists, scalars) or raises a one-line
:class:`~fpik_codegen.errors.SpecError`. It is the first step of the validation layer, so that
nothing later has to guard against the document's size:

- safe tags only (``yaml.SafeLoader``: no tag builds a Python object), duplicate keys refused;
- at most :data:`MAX_CHARS` characters, nodes nested at most :data:`MAX_DEPTH` deep (PyYAML's
  composer recurses once per level: 10,000 levels would be a RecursionError);
- aliases are counted on the composed node graph *before* anything is constructed: the document
  with every alias expanded may have at most :data:`MAX_NODES` nodes and :data:`MAX_SCALAR_CHARS`
  characters of scalars, so a 700-byte "billion laughs" bomb fails in microseconds instead of
  expanding into gigabytes when a message formats it;
- a scalar is at most :data:`MAX_SCALAR` characters, a number literal at most
  :data:`MAX_NUMBER_CHARS` (Python refuses to convert integers of more than 4300 digits);
- a value PyYAML cannot construct (``2001-13-45`` as a timestamp) and PyYAML's reader errors
  (NUL bytes, control characters) become one-line messages with line and column.
"""

from __future__ import annotations

from typing import Any

import yaml

from fpik_codegen.errors import SpecError, quote

#: Longest arm file, in characters.
MAX_CHARS = 1 << 20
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


class _Limit(yaml.MarkedYAMLError):
    """A bound of this module exceeded, at a place in the document."""


class BoundedLoader(yaml.SafeLoader):
    """SafeLoader that bounds nesting while composing and refuses duplicate mapping keys."""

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


def _construct_mapping(loader: BoundedLoader, node: yaml.MappingNode, deep: bool = False) -> Any:
    seen: set[Any] = set()
    for key_node, _ in node.value:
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
        raise SpecError("", f"larger than {MAX_CHARS // (1 << 20)} MiB, not an arm file")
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

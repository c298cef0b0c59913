"""Reading a scenario file into plain data, safely: the only place YAML is parsed.

Why a reader of its own: ``yaml.safe_load`` takes any text it is given and builds whatever it
describes. A hostile or broken file can make it (or whatever reads its result) fail badly: a
Latin-1 file raises ``UnicodeDecodeError``, deep nesting ``RecursionError``, nine aliases per level
expand a 4 KB file into millions of values (and an error message that repeats them all), and
duplicate keys are silently resolved to the last one. Each of these is refused here, before any
document is built, with one line saying what was found and what was expected:

- the file is at most :data:`MAX_FILE_BYTES` long and UTF-8 (a UTF-8 byte-order mark is allowed);
- nesting is at most :data:`MAX_DEPTH` levels, checked on the brackets in one linear pass
  first (PyYAML's scanner is quadratic in bracket depth), then in the recursive composer, which
  so stops long before Python's stack does;
- the document, with every alias expanded, has at most :data:`MAX_NODES` values; counted on the
  composed node graph, where an alias is a shared node, so the count costs one visit per node;
- no alias refers to a collection that contains it; every mapping key is plain text and appears
  once in its mapping; no value is longer than :data:`MAX_SCALAR_CHARS` characters.

Numbers like ``1e-4`` are floats, as in YAML 1.2 and JSON (PyYAML's YAML 1.1 reads them as text).
"""

from __future__ import annotations

import codecs
import re
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

#: A scenario file is a few KB (the fully resolved scenario is about 3 KB of YAML).
MAX_FILE_BYTES = 64 * 1024
#: The schema is five levels deep (``learner.potentials.point_static.p0`` in a document).
MAX_DEPTH = 12
#: The fully resolved scenario has about 150 values; obstacles add ten each.
MAX_NODES = 5000
#: No value of the schema is longer (a description has at most 200 characters); longer text
#: is refused before it is converted (Python refuses ints of more than 4300 digits).
MAX_SCALAR_CHARS = 1000
#: Values and snippets quoted in messages are cut to about this many characters.
SHOWN_CHARS = 60

_STR_TAG = "tag:yaml.org,2002:str"
_MERGE_TAG = "tag:yaml.org,2002:merge"


class DocumentError(ValueError):
    """A file that is not a readable YAML document: ``key_path`` ('' for the whole file) and
    the problem (``got ...; expected ...``)."""

    def __init__(self, key_path: str, problem: str) -> None:
        self.key_path = key_path
        self.problem = problem
        super().__init__(f"{key_path}: {problem}" if key_path else problem)

    def __reduce__(self) -> tuple:
        return type(self), (self.key_path, self.problem)


def shorten(value: Any, limit: int = SHOWN_CHARS) -> str:
    """``repr(value)`` cut to about ``limit`` characters, with the full length said."""
    text = " ".join(repr(value).split())  # one line, whatever the value holds
    if len(text) <= limit:
        return text
    return f"{text[: limit - 20]}... ({len(text)} chars)"


class _Loader(yaml.SafeLoader):
    """The safe loader with YAML 1.2 floats (``1e-4``, ``6E3``) instead of YAML 1.1 text, and a
    depth limit in the (recursive) composer, so deep nesting stops before the stack does."""

    _depth = 0

    def compose_node(self, parent: Node | None, index: Any) -> Node:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise DocumentError("", _too_deep(self.peek_event().start_mark.line + 1))
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+][0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _read_bytes(file: Path) -> bytes:
    try:
        with open(file, "rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise DocumentError("", f"cannot read file ({exc.strerror or exc})") from exc
    if len(raw) > MAX_FILE_BYTES:
        raise DocumentError(
            "", f"got more than {MAX_FILE_BYTES} bytes; expected a scenario file of a few KB"
        )
    return raw


def _decode(raw: bytes) -> str:
    for bom, name in (
        (codecs.BOM_UTF32_LE, "UTF-32"),
        (codecs.BOM_UTF32_BE, "UTF-32"),
        (codecs.BOM_UTF16_LE, "UTF-16"),
        (codecs.BOM_UTF16_BE, "UTF-16"),
    ):
        if raw.startswith(bom):
            raise DocumentError("", f"got {name} text; expected UTF-8 (save the file as UTF-8)")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        before = raw[: exc.start]
        line = before.count(b"\n") + 1
        column = exc.start - (before.rfind(b"\n") + 1) + 1
        byte = raw[exc.start]
        raise DocumentError(
            "",
            f"got byte 0x{byte:02X} at line {line}, column {column}; expected UTF-8 text "
            "(a Latin-1 or other 8-bit file? save it as UTF-8)",
        ) from None


def _yaml_problem(exc: yaml.YAMLError, text: str) -> str:
    if isinstance(exc, yaml.reader.ReaderError):
        before = text[: exc.position]
        line, column = before.count("\n") + 1, exc.position - (before.rfind("\n") + 1) + 1
        return (
            f"got the character {chr(exc.character)!r} at line {line}, column {column}; "
            "expected printable text (malformed YAML)"
        )
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
    if len(problem) > 120:
        problem = problem[:100] + "..."
    return f"got malformed YAML{where} ({problem}); expected a YAML document of scenario keys"


def _check_flow_depth(text: str) -> None:
    """Bracket nesting outside quotes and comments, in one linear pass.

    PyYAML's scanner looks ahead over nested flow collections (``[[[[...``) in quadratic time
    before the parser sees the first of them, so deep brackets are counted here first. Brackets
    in plain text count too: a false alarm needs 13 of them nested inside one value.
    """
    depth, quote, prev = 0, "", "\n"
    line = 1
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch == "\n":
            line += 1
        if quote:
            if ch == "\\" and quote == '"':
                i += 1
            elif ch == quote:
                quote = ""
        elif ch == "#" and prev in " \t\n":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        elif ch in "'\"" and prev in " \t\n[{,:":
            quote = ch
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                raise DocumentError("", _too_deep(line))
        elif ch in "]}":
            depth = max(0, depth - 1)
        prev = ch
        i += 1


def _too_deep(line: int) -> str:
    return (
        f"got nesting deeper than {MAX_DEPTH} levels at line {line}; "
        f"expected at most {MAX_DEPTH} (the schema is 5 levels deep)"
    )


def _children(node: Node) -> list[Node]:
    if isinstance(node, SequenceNode):
        return list(node.value)
    if isinstance(node, MappingNode):
        return [n for kv in node.value for n in kv]
    return []


def _expanded_size(root: Node) -> int:
    """Values in the document with every alias expanded (one visit per node, no recursion)."""
    size: dict[int, int] = {}
    active: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            active.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in _children(node))
            continue
        if key in size:
            continue
        if key in active:
            line = node.start_mark.line + 1
            raise DocumentError(
                "", f"got an alias at line {line} inside its own anchor; expected a tree"
            )
        active.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in size)
    return size[id(root)]


def _check_keys(root: Node) -> None:
    """Every mapping key is text and unique in its mapping (the tree is small by now)."""
    stack: list[tuple[Node, str]] = [(root, "")]
    while stack:
        node, path = stack.pop()
        if isinstance(node, ScalarNode) and len(node.value) > MAX_SCALAR_CHARS:
            raise DocumentError(
                path,
                f"got a value of {len(node.value)} characters (line {node.start_mark.line + 1}); "
                f"expected at most {MAX_SCALAR_CHARS}",
            )
        if isinstance(node, SequenceNode):
            stack.extend((c, f"{path}[{i}]") for i, c in enumerate(node.value))
        elif isinstance(node, MappingNode):
            first: dict[str, int] = {}
            for k, v in node.value:
                if k.tag == _MERGE_TAG:
                    stack.append((v, path))
                    continue
                if not isinstance(k, ScalarNode) or k.tag != _STR_TAG:
                    shown = (
                        f"the key {shorten(k.value)}"
                        if isinstance(k, ScalarNode)
                        else "a list or mapping as a key"
                    )
                    raise DocumentError(
                        path,
                        f"got {shown} (line {k.start_mark.line + 1}); expected a text key",
                    )
                sub = f"{path}.{k.value}" if path else str(k.value)
                line = k.start_mark.line + 1
                if k.value in first:
                    raise DocumentError(
                        sub,
                        f"got this key a second time at line {line}; expected each key once "
                        f"(first at line {first[k.value]})",
                    )
                first[k.value] = line
                stack.append((v, sub))


def read_document(file: str | Path) -> Any:
    """The file's single YAML document as plain data; raises :class:`DocumentError`."""
    text = _decode(_read_bytes(Path(file)))
    _check_flow_depth(text)
    try:
        loader = _Loader(text)
    except yaml.YAMLError as exc:
        raise DocumentError("", _yaml_problem(exc, text)) from None
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        count = _expanded_size(node)
        if count > MAX_NODES:
            raise DocumentError(
                "",
                f"got {count} values with the aliases expanded; expected at most {MAX_NODES}",
            )
        _check_keys(node)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise DocumentError("", _yaml_problem(exc, text)) from None
    except DocumentError:
        raise
    except (ValueError, OverflowError) as exc:  # a scalar PyYAML resolved but cannot convert
        raise DocumentError("", f"got a value that cannot be read ({shorten(str(exc))})") from None
    finally:
        loader.dispose()

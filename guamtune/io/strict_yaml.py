"""Strict reading of a YAML document: every key known, every value of the right type and range.

The one reader of the project's YAML files (scenarios, controllers, bounds); it knows files, not their content.

A mistake raises ``GuamtuneInputError`` with one paragraph that names the file, the key path and its line,
e.g. ``configs/scenarios/x.yaml: key 'faults[0].factor': must be between 0 and 1, got 1.5 (line 12).``
Code that does not know the file (a parameter dataclass checking itself) raises ``FieldError`` with a key
relative to its section; the section that called it adds the file, the full path and the line.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterable, NoReturn, Sequence

import yaml

from guamtune.errors import GuamtuneInputError

#: The default of a key that must be given.
REQUIRED = object()


class FieldError(GuamtuneInputError):
    """A bad value of ``key`` (relative to the section being read), found where the file is not known."""

    def __init__(self, key: str, detail: str) -> None:
        super().__init__(f"key '{key}': {detail}")
        self.key = key
        self.detail = detail


def describe(value: Any) -> str:
    """A value as the user wrote it, with its YAML type where that explains the error."""
    if isinstance(value, str):
        return f"'{value}' (text)"
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    return repr(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _number_hint(value: Any) -> str:
    """YAML 1.1 reads ``1e3`` (no dot) as text: say so, since it looks like a number."""
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return ""
        return " (YAML reads this as text: write it with a dot and a signed exponent, like 1.0e+3)"
    return ""


def _line_map(node: yaml.Node, path: str, lines: dict[str, int], file: str) -> None:
    """Record the 1-based line of every key path under ``node``; duplicate keys are an error."""
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            key = str(key_node.value)
            sub = f"{path}.{key}" if path else key
            if key in seen:
                raise GuamtuneInputError(
                    f"{file}: key '{sub}' is given twice (line {key_node.start_mark.line + 1}): keep one."
                )
            seen.add(key)
            lines[sub] = key_node.start_mark.line + 1
            _line_map(value_node, sub, lines, file)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            sub = f"{path}[{i}]"
            lines[sub] = item.start_mark.line + 1
            _line_map(item, sub, lines, file)


class Document:
    """A parsed YAML file, its key -> line map, and the error messages that name them."""

    def __init__(self, path: str | Path, kind: str) -> None:
        self.path = Path(path)
        self.file = str(path)
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise GuamtuneInputError(f"{self.file}: no such {kind} file.") from None
        except IsADirectoryError:
            raise GuamtuneInputError(f"{self.file}: is a directory, not a {kind} file.") from None
        except UnicodeDecodeError as exc:
            raise GuamtuneInputError(f"{self.file}: not a text {kind} file (not UTF-8 at byte {exc.start}).") from None
        except OSError as exc:
            raise GuamtuneInputError(f"{self.file}: cannot read the {kind} file ({exc.strerror or exc}).") from None
        if self.path.suffix.lower() == ".json":
            node, data = self._json(text)
        else:
            node, data = self._yaml(text)
        self.lines: dict[str, int] = {}
        if node is not None:
            _line_map(node, "", self.lines, self.file)
        if not isinstance(data, dict):
            raise GuamtuneInputError(f"{self.file}: a {kind} file must be a mapping of keys, got {describe(data)}.")
        self.data: dict[str, Any] = data

    def _yaml(self, text: str) -> tuple[yaml.Node | None, Any]:
        try:
            return yaml.compose(text, Loader=yaml.SafeLoader), yaml.safe_load(text)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
            problem = " ".join(str(exc.problem or exc.context or "").split())
            raise GuamtuneInputError(f"{self.file}: YAML syntax error{where}: {problem}.") from None
        except yaml.YAMLError as exc:
            raise GuamtuneInputError(f"{self.file}: YAML error: {' '.join(str(exc).split())}.") from None

    def _json(self, text: str) -> tuple[yaml.Node | None, Any]:
        """A JSON file, read as JSON (``1e-05`` is a number, which YAML 1.1 reads as text); its lines from the YAML
        composer, which reads JSON as YAML (none where it cannot, e.g. tabs)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise GuamtuneInputError(
                f"{self.file}: JSON syntax error at line {exc.lineno}, column {exc.colno}: {exc.msg}."
            ) from None
        try:
            node = yaml.compose(text, Loader=yaml.SafeLoader)
        except yaml.YAMLError:
            node = None
        return node, data

    @classmethod
    def in_memory(cls, data: dict[str, Any], source: str) -> "Document":
        """A mapping that is no file (a search's candidate parameters), read as strictly; messages name ``source``."""
        doc = cls.__new__(cls)
        doc.path, doc.file, doc.lines, doc.data = Path(source), source, {}, dict(data)
        return doc

    def fail(self, key: str, detail: str) -> NoReturn:
        """Raise the one-paragraph error about ``key`` (a full key path)."""
        line = self.lines.get(key)
        where = f" (line {line})" if line is not None else ""
        detail = detail.rstrip(".")
        raise GuamtuneInputError(f"{self.file}: key '{key}': {detail}{where}.")

    def root(self) -> "Section":
        return Section(self, "", self.data)

    def resolve(self, relative: str) -> Path:
        """A path written in the file, relative to the file's directory."""
        p = Path(relative).expanduser()
        return p if p.is_absolute() else self.path.parent / p


class Section:
    """One mapping of the document at a key path; reads its keys strictly and rejects the unread ones."""

    def __init__(self, doc: Document, path: str, mapping: dict[str, Any]) -> None:
        self.doc = doc
        self.path = path
        self.mapping = mapping
        self._read: set[str] = set()

    def key(self, name: str) -> str:
        """The full key path of ``name`` in this section."""
        return f"{self.path}.{name}" if self.path else name

    def fail(self, name: str, detail: str) -> NoReturn:
        self.doc.fail(self.key(name), detail)

    def has(self, name: str) -> bool:
        return name in self.mapping and self.mapping[name] is not None

    def _get(self, name: str, default: Any) -> tuple[bool, Any]:
        """``(True, value)`` when the key has a value, else ``(False, default)``; a missing required key fails."""
        self._read.add(name)
        value = self.mapping.get(name)
        if value is not None:
            return True, value
        if default is REQUIRED:
            if name in self.mapping:
                self.fail(name, "needs a value")
            where = f"'{self.path}'" if self.path else "the file"
            line = f" (line {self.doc.lines[self.path]})" if self.path in self.doc.lines else ""
            raise GuamtuneInputError(f"{self.doc.file}: key '{self.key(name)}' is missing: {where} needs it{line}.")
        return False, default

    def raw(self, name: str, default: Any = REQUIRED) -> Any:
        """The value of ``name`` as written (unchecked: the caller checks it); ``default`` when absent."""
        return self._get(name, default)[1]

    def boolean(self, name: str, default: Any = REQUIRED) -> Any:
        """``true`` or ``false``; ``default`` when absent."""
        given, value = self._get(name, default)
        if given and not isinstance(value, bool):
            self.fail(name, f"must be true or false, got {describe(value)}")
        return value

    def number(
        self,
        name: str,
        default: Any = REQUIRED,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
    ) -> Any:
        """A finite number within ``[lo, hi]`` (open ends where asked); ``default`` when absent."""
        given, value = self._get(name, default)
        if not given:
            return value
        return self.check_number(name, value, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open)

    def check_number(
        self,
        name: str,
        value: Any,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
        hi_open: bool = False,
    ) -> float:
        if not _is_number(value):
            self.fail(name, f"must be a number, got {describe(value)}{_number_hint(value)}")
        value = float(value)
        if not math.isfinite(value):
            self.fail(name, f"must be a finite number, got {value}")
        below = lo is not None and (value <= lo if lo_open else value < lo)
        above = hi is not None and (value >= hi if hi_open else value > hi)
        if below or above:
            self.fail(name, f"{_range_text(lo, hi, lo_open, hi_open)}, got {value:g}")
        return value

    def integer(self, name: str, default: Any = REQUIRED, *, lo: int | None = None, hi: int | None = None) -> Any:
        given, value = self._get(name, default)
        if not given:
            return value
        if not isinstance(value, int) or isinstance(value, bool):
            self.fail(name, f"must be a whole number, got {describe(value)}")
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            self.fail(name, f"{_range_text(lo, hi, False, False)}, got {value}")
        return int(value)

    def text(self, name: str, default: Any = REQUIRED) -> Any:
        given, value = self._get(name, default)
        if not given:
            return value
        if not isinstance(value, str):
            self.fail(name, f"must be text, got {describe(value)}")
        return value

    def choice(self, name: str, choices: Sequence[str], default: Any = REQUIRED) -> Any:
        given, value = self._get(name, default)
        if not given:
            return value
        if not isinstance(value, str) or value not in choices:
            self.fail(name, f"must be one of {', '.join(choices)}, got {describe(value)}")
        return value

    def vector(
        self, name: str, n: int, default: Any = REQUIRED, *, lo: float | None = None, hi: float | None = None,
        lo_open: bool = False,
    ) -> Any:
        """A list of ``n`` finite numbers, each within ``[lo, hi]`` (above ``lo`` when ``lo_open``), as a tuple."""
        given, value = self._get(name, default)
        if not given:
            return value
        if not isinstance(value, list) or len(value) != n:
            self.fail(name, f"must be a list of {n} numbers, got {describe(value)}")
        out = []
        for i, v in enumerate(value):
            if not _is_number(v) or not math.isfinite(float(v)):
                self.fail(f"{name}[{i}]", f"must be a finite number, got {describe(v)}{_number_hint(v)}")
            if (lo is not None and (v <= lo if lo_open else v < lo)) or (hi is not None and v > hi):
                self.fail(f"{name}[{i}]", f"{_range_text(lo, hi, lo_open, False)}, got {float(v):g}")
            out.append(float(v))
        return tuple(out)

    def section(self, name: str, *, required: bool = False) -> "Section":
        """The mapping under ``name`` (empty when absent and not required)."""
        given, value = self._get(name, REQUIRED if required else None)
        if not given:
            return Section(self.doc, self.key(name), {})
        if not isinstance(value, dict):
            self.fail(name, f"must be a mapping of keys, got {describe(value)}")
        return Section(self.doc, self.key(name), value)

    def sections(self, name: str) -> list["Section"]:
        """The list of mappings under ``name`` (empty when absent)."""
        given, value = self._get(name, None)
        if not given:
            return []
        if not isinstance(value, list):
            self.fail(name, f"must be a list, got {describe(value)}")
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, dict):
                self.fail(f"{name}[{i}]", f"must be a mapping of keys, got {describe(item)}")
            out.append(Section(self.doc, f"{self.key(name)}[{i}]", item))
        return out

    def done(self, known: Iterable[str] | None = None, context: str = "") -> None:
        """Reject keys that were not read: ``known`` lists the keys valid here (default: those read)."""
        valid = sorted(set(known) if known is not None else self._read)
        for name in self.mapping:
            if name not in self._read:
                what = f"unknown key{context}" if context else "unknown key"
                self.fail(str(name), f"{what} (keys here: {', '.join(valid)})")

    def reraise(self, exc: FieldError) -> NoReturn:
        """Turn a ``FieldError`` raised for one of this section's keys into the full message."""
        self.fail(exc.key, exc.detail)


def _range_text(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    def fmt(x: float) -> str:
        return f"{x:g}"

    if lo is not None and hi is not None:
        if not lo_open and not hi_open:
            return f"must be between {fmt(lo)} and {fmt(hi)}"
        left = "above" if lo_open else "at least"
        right = "below" if hi_open else "at most"
        return f"must be {left} {fmt(lo)} and {right} {fmt(hi)}"
    if lo is not None:
        return f"must be {'above' if lo_open else 'at least'} {fmt(lo)}"
    return f"must be {'below' if hi_open else 'at most'} {fmt(hi)}"

"""A controller parameter's declaration: one line checks a controller file, a search's fixed values and bounds,
and documents the parameter (``guamtune controllers``)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from guamtune.io.strict_yaml import Section


@dataclass(frozen=True)
class Parameter:
    """A key of a controller's mapping: its type, valid range, default, unit and meaning.

    ``kind`` is "number", "integer", "choice" (one of ``choices``) or "vector" (``length`` numbers, each in the
    range); ``lower`` is excluded from the range when ``lower_open``.
    """

    name: str
    kind: str
    lower: float | None = None
    upper: float | None = None
    default: Any = None
    unit: str = ""
    doc: str = ""
    lower_open: bool = False
    choices: tuple[str, ...] = ()
    length: int = 0

    @property
    def numeric(self) -> bool:
        return self.kind in ("number", "integer")

    def read(self, sec: Section) -> Any:
        """The checked value of this parameter's key in ``sec``."""
        if self.kind == "number":
            return sec.number(self.name, lo=self.lower, hi=self.upper, lo_open=self.lower_open)
        if self.kind == "integer":
            return sec.integer(self.name, lo=self.lower, hi=self.upper)
        if self.kind == "choice":
            return sec.choice(self.name, self.choices)
        return sec.vector(self.name, self.length, lo=self.lower, hi=self.upper, lo_open=self.lower_open)

    @property
    def type_text(self) -> str:
        """The type as a table shows it, e.g. ``vector(8)``."""
        return f"vector({self.length})" if self.kind == "vector" else self.kind

    @property
    def range_text(self) -> str:
        """The valid values as a table shows them: ``[0.005, 1]``, ``(0, inf)``, ``daqp | osqp``."""
        if self.kind == "choice":
            return " | ".join(self.choices)
        lo = "-inf" if self.lower is None else f"{self.lower:g}"
        hi = "inf" if self.upper is None else f"{self.upper:g}"
        return f"{'(' if self.lower_open or self.lower is None else '['}{lo}, {hi}{')' if self.upper is None else ']'}"

    @property
    def default_text(self) -> str:
        """The default as a table shows it: a vector's runs of equal values as ``n x value``."""
        value = self.default
        if value is None:
            return "unset"
        if not isinstance(value, (tuple, list)):
            return value if isinstance(value, str) else f"{value:g}"
        runs = [(v, len(list(group))) for v, group in itertools.groupby(value)]
        text = ", ".join(f"{n} x {v:.4g}" if n > 1 else f"{v:.4g}" for v, n in runs)
        return text if len(runs) == 1 else f"[{text}]"


def parameter_table(parameters: Iterable[Parameter]) -> dict[str, Parameter]:
    """Parameters by name, in their order."""
    return {p.name: p for p in parameters}


def read_parameters(sec: Section, parameters: Mapping[str, Parameter]) -> dict[str, Any]:
    """The checked values of the declared keys ``sec`` gives (the caller rejects the others: ``sec.done``)."""
    return {name: parameters[name].read(sec) for name in sec.mapping if name in parameters}

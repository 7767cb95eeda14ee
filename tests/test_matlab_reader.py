"""The MATLAB-subset reader on its own: statements, polynomial sums, constant arithmetic, a script's assignments."""

from __future__ import annotations

from pathlib import Path

import pytest

from guamtune.errors import GuamDataError
from guamtune.io.matlab.expressions import Script, arith, parse_polynomial
from guamtune.io.matlab.source import ParseError, Source, split_statements

SCRIPT = """\
n = SimIn.n; % from the input structure
if strcmp(kind, 'Fast')
  x = 2*n;
elseif strcmp(kind, 'Slow')
  x = 3*n + ...
      1;
else
  x = 0;
end
for i=1:2
  y = i;
end
M = [1 -2
     3 4]';
"""


def _source(text: str) -> Source:
    stmts, comments = split_statements(text)
    return Source(path=Path("/x/script.m"), rel="script.m", stmts=stmts, comments=comments)


def test_statements_lines_and_comments():
    stmts, comments = split_statements(SCRIPT)
    by_text = {" ".join(s.text.split()): s.line for s in stmts}
    assert by_text["x = 3*n + 1"] == 5  # the continuation joins lines 5 and 6
    assert by_text["M = [1 -2; 3 4]'"] == 13  # a newline inside [...] is a row separator
    assert "y = i" in by_text and len(stmts) == 12
    assert comments == [(1, " from the input structure")]
    with pytest.raises(ParseError) as err:
        split_statements("a = 1;\nb = (2 + 3;\n")
    assert err.value.line == 2


def test_script_takes_the_named_branch_and_reads_seeds():
    slow = Script.build(_source(SCRIPT), "Slow", {"SimIn.n": 5.0})
    x, line = slow.value("x")
    assert x.tolist() == [[16.0]] and line == 5
    assert Script.build(_source(SCRIPT), "Fast", {"SimIn.n": 5.0}).value("x")[0].tolist() == [[10.0]]
    assert slow.value("M")[0].tolist() == [[1.0, 3.0], [-2.0, 4.0]]
    assert slow.value("never_set") is None
    with pytest.raises(GuamDataError, match=r"script.m, line 11: .*'y' is set here in a way"):
        slow.value("y")  # assigned in a loop: not followed
    with pytest.raises(GuamDataError, match=r"line 1: .*'SimIn.n' is not defined"):
        Script.build(_source(SCRIPT), "Slow", {}).value("x")


def test_polynomial_and_arithmetic():
    st, bad = split_statements("R = 2 .* X.^2 .* Y - 3 .* 1;\nR = X .* Z")[0]

    def xy(name: str) -> str | None:
        return name if name in ("X", "Y") else None

    assert parse_polynomial(st, st.text.index("=") + 1, xy, "X or Y") == [[2.0, [["X", 2], ["Y", 1]]], [-3.0, []]]
    with pytest.raises(ParseError, match="'Z' is not X or Y") as err:
        parse_polynomial(bad, bad.text.index("=") + 1, xy, "X or Y")
    assert err.value.line == 2
    assert arith("8 + 1/(-2)") == 7.5
    assert arith("(1 + 2) * 3 - 4") == 5.0
    with pytest.raises(ValueError):
        arith("x + 1")

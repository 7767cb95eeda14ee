"""MATLAB source as logical statements, and the tokens of one statement.

A subset of MATLAB's lexical rules, enough for generated model files and setup scripts: ``;``/``,``/newline
statement ends, ``...`` continuations, ``%`` and ``%{ %}`` comments, strings versus the transpose quote, and
newlines inside ``[...]`` as row separators.  Every failure is a :class:`ParseError` carrying the line.
"""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass
from pathlib import Path

from guamtune.errors import GuamDataError

# --------------------------------------------------------------------------------------------------------------
# MATLAB source as logical statements
# --------------------------------------------------------------------------------------------------------------


class ParseError(Exception):
    """A parse failure at a line of the file being read; turned into a GuamDataError naming the file."""

    def __init__(self, msg: str, line: int) -> None:
        super().__init__(msg)
        self.msg = msg
        self.line = line


@dataclass(frozen=True)
class Stmt:
    """One MATLAB statement with comments and ``...`` continuations removed; ``line_at`` maps offsets to lines."""

    text: str
    line: int
    marks: tuple[tuple[int, int], ...]

    def line_at(self, offset: int) -> int:
        i = bisect.bisect_right([m[0] for m in self.marks], offset) - 1
        return self.marks[max(i, 0)][1]


@dataclass
class Source:
    """A MATLAB file as statements and comments; ``error`` makes the message that names the file and line."""

    path: Path  # full path, for messages
    rel: str  # checkout-relative path, for provenance
    stmts: list[Stmt]
    comments: list[tuple[int, str]]

    def error(self, msg: str, line: int) -> GuamDataError:
        return GuamDataError(f"{self.path}, line {line}: cannot import: {msg}.")


_TRANSPOSE_AFTER = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_)]}.'")


def split_statements(text: str) -> tuple[list[Stmt], list[tuple[int, str]]]:
    """Split MATLAB source into statements (``;``, ``,`` or a newline at bracket depth 0 end one).

    Inside ``[...]`` a newline is a row separator, as in MATLAB.  Comments (``%``, ``%{ ... %}``) are
    collected separately with their line numbers.
    """
    stmts: list[Stmt] = []
    comments: list[tuple[int, str]] = []
    buf: list[str] = []
    marks: list[tuple[int, int]] = []
    stack: list[str] = []
    start_line = 0
    in_block_comment = False

    def flush() -> None:
        nonlocal buf, marks
        raw = "".join(buf)
        lead = len(raw) - len(raw.lstrip())
        body = raw.strip()
        if body:
            shifted = tuple((max(0, off - lead), ln) for off, ln in marks) or ((0, start_line),)
            first_line = [ln for off, ln in shifted if off == 0][-1]  # the line of the first non-blank character
            stmts.append(Stmt(body, first_line, shifted))
        buf = []
        marks = []

    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if in_block_comment:
            if stripped == "%}":
                in_block_comment = False
            comments.append((lineno, line))
            continue
        if stripped == "%{":
            in_block_comment = True
            continue
        if not buf:
            start_line = lineno
        marks.append((len(buf), lineno))
        i, n = 0, len(line)
        continued = False
        while i < n:
            ch = line[i]
            if ch == "%":
                comments.append((lineno, line[i + 1 :]))
                break
            if line.startswith("...", i):
                continued = True
                buf.append(" ")
                break
            if ch in "'\"":
                prev = buf[-1][-1] if buf and buf[-1] else ""
                if ch == "'" and prev and prev in _TRANSPOSE_AFTER:
                    buf.append(ch)
                    i += 1
                    continue
                j = i + 1
                while j < n:
                    if line[j] == ch:
                        if j + 1 < n and line[j + 1] == ch:
                            j += 2
                            continue
                        break
                    j += 1
                if j >= n:
                    raise ParseError("unterminated string", lineno)
                buf.append(line[i : j + 1])
                i = j + 1
                continue
            if ch in "([{":
                stack.append(ch)
            elif ch in ")]}":
                if not stack or "([{"[")]}".index(ch)] != stack[-1]:
                    raise ParseError(f"unbalanced '{ch}'", lineno)
                stack.pop()
            elif ch in ";," and not stack:
                flush()
                i += 1
                if not buf:
                    start_line = lineno
                marks.append((len(buf), lineno))
                continue
            buf.append(ch)
            i += 1
        if continued:
            continue
        if stack:
            if stack[-1] == "[" or stack[-1] == "{":
                tail = "".join(buf).rstrip()
                if tail and tail[-1] not in "[;,":
                    buf.append(";")
            else:
                buf.append(" ")
            continue
        flush()
    if stack:
        raise ParseError(f"'{stack[-1]}' is never closed", start_line)
    flush()
    return stmts, comments


# --------------------------------------------------------------------------------------------------------------
# Tokens
# --------------------------------------------------------------------------------------------------------------

NUM = r"(?:\d+(?:\.(?![*/^'\\])\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_TOKEN_RE = re.compile(
    rf"(?P<ws>\s+)|(?P<num>{NUM})|(?P<name>[A-Za-z_]\w*)"
    r"|(?P<op>\.\*|\.\^|\./|\.'|==|~=|<=|>=|&&|\|\||[-+*/^()\[\],;<>=&|~'{}:.])"
)


@dataclass(frozen=True)
class Tok:
    kind: str  # num, name, op, end
    text: str
    pos: int
    space_before: bool


def tokenize(stmt: Stmt, start: int = 0) -> list[Tok]:
    text = stmt.text
    toks: list[Tok] = []
    pos = start
    space = False
    while pos < len(text):
        m = _TOKEN_RE.match(text, pos)
        if m is None:
            raise ParseError(f"unexpected character {text[pos]!r}", stmt.line_at(pos))
        kind = m.lastgroup or "op"
        if kind == "ws":
            space = True
        else:
            toks.append(Tok(kind, m.group(), pos, space))
            space = False
        pos = m.end()
    toks.append(Tok("end", "", len(text), space))
    return toks


class Cursor:
    def __init__(self, stmt: Stmt, toks: list[Tok]) -> None:
        self.stmt = stmt
        self.toks = toks
        self.i = 0

    @property
    def tok(self) -> Tok:
        return self.toks[self.i]

    def peek(self, k: int = 1) -> Tok:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def take(self) -> Tok:
        t = self.toks[self.i]
        if t.kind != "end":
            self.i += 1
        return t

    def error(self, msg: str, tok: Tok | None = None) -> ParseError:
        t = tok or self.tok
        return ParseError(msg, self.stmt.line_at(t.pos))

    def expect_op(self, op: str) -> Tok:
        if self.tok.kind != "op" or self.tok.text != op:
            raise self.error(f"expected '{op}' but found {self.tok.text or 'the end of the statement'!r}")
        return self.take()


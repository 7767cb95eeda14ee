"""MATLAB expressions: polynomial right-hand sides, constant arithmetic, and a script's assignments evaluated.

:func:`parse_polynomial` reads the ``coef .* X.^p .* ... + ...`` sums of generated response-surface files;
:class:`Script` follows the plain assignments of a setup script and evaluates them with :class:`Evaluator`
(numbers, matrices, ``ones/zeros/eye/diag/repmat``, a few elementary functions and arithmetic).
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from guamtune.io.matlab.source import Cursor, ParseError, Source, Stmt, Tok, tokenize

# --------------------------------------------------------------------------------------------------------------
# Polynomial expressions: sum of coef .* X.^p .* ...
# --------------------------------------------------------------------------------------------------------------

Term = list  # [coef, [[var, power], ...]]


def parse_polynomial(stmt: Stmt, start: int, variable: Callable[[str], str | None], what: str) -> list[Term]:
    """Parse ``c1 .* X .* Y.^2 + c2 .* 1 + ...`` from ``stmt.text[start:]`` into ``[[coef, [[var, p], ...]], ...]``.

    ``variable(name)`` maps a source name to the database variable, or ``None`` when the name is not allowed.
    """
    cur = Cursor(stmt, tokenize(stmt, start))
    terms: list[Term] = []
    if cur.tok.kind == "end":
        raise cur.error("empty expression")
    first = True
    while cur.tok.kind != "end":
        if not first:
            if not (cur.tok.kind == "op" and cur.tok.text in ("+", "-")):
                raise cur.error(f"expected '+' or '-' between terms but found {cur.tok.text!r}")
        sign = 1.0
        while cur.tok.kind == "op" and cur.tok.text in ("+", "-"):
            if cur.take().text == "-":
                sign = -sign
        first = False
        coef: float | None = None
        factors: dict[str, int] = {}
        while True:
            t = cur.take()
            if t.kind == "num":
                val = float(t.text)
                coef = val if coef is None else coef * val
            elif t.kind == "name":
                var = variable(t.text)
                if var is None:
                    raise cur.error(f"'{t.text}' is not {what}", t)
                power = 1
                if cur.tok.kind == "op" and cur.tok.text in (".^", "^"):
                    cur.take()
                    if cur.tok.kind == "op" and cur.tok.text == "+":
                        cur.take()
                    p = cur.take()
                    if p.kind != "num" or not p.text.isdigit() or int(p.text) < 1:
                        raise cur.error(f"expected a positive integer power after '{t.text}.^' but found {p.text!r}", p)
                    power = int(p.text)
                factors[var] = factors.get(var, 0) + power
            else:
                raise cur.error(f"expected a number or a variable but found {t.text or 'the end of the statement'!r}", t)
            if cur.tok.kind == "op" and cur.tok.text in (".*", "*"):
                cur.take()
                continue
            break
        value = 1.0 if coef is None else coef
        terms.append([value if sign > 0 else -value, [[v, p] for v, p in factors.items()]])
    return terms


def arith(text: str) -> float:
    """Evaluate a constant arithmetic expression such as ``8 + 1/(-2)``; nothing but numbers and + - * /."""
    node = ast.parse(text.strip(), mode="eval").body

    def ev(n: ast.AST) -> float:
        if isinstance(n, ast.Constant) and isinstance(n.value, (int, float)) and not isinstance(n.value, bool):
            return float(n.value)
        if isinstance(n, ast.UnaryOp) and isinstance(n.op, (ast.USub, ast.UAdd)):
            v = ev(n.operand)
            return -v if isinstance(n.op, ast.USub) else v
        if isinstance(n, ast.BinOp) and isinstance(n.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
            a, b = ev(n.left), ev(n.right)
            if isinstance(n.op, ast.Add):
                return a + b
            if isinstance(n.op, ast.Sub):
                return a - b
            if isinstance(n.op, ast.Mult):
                return a * b
            return a / b
        raise ValueError("not a constant arithmetic expression")

    return ev(node)


# --------------------------------------------------------------------------------------------------------------
# A small MATLAB expression interpreter for scripts of assignments
# --------------------------------------------------------------------------------------------------------------


class EvalError(Exception):
    def __init__(self, msg: str, line: int) -> None:
        super().__init__(msg)
        self.msg = msg
        self.line = line


@dataclass
class Assign:
    target: str
    stmt: Stmt
    index: int  # statement number, for "the value as of this statement"
    rhs_start: int
    value: np.ndarray | None = None


@dataclass
class Script:
    """The assignments of a MATLAB script as it runs for one configuration, evaluated on demand.

    Only plain ``NAME = expr`` statements are followed.  In an ``if``/``elseif`` chain the branch whose condition
    names ``branch`` is taken and the others are skipped; a name assigned inside a loop, a ``switch`` or by
    an indexed assignment is marked as not followed, and asking for it is an error naming that line.  ``seeds``
    are the values of names the script reads without setting them (``pi``, fields of its input structure).
    """

    src: Source
    branch: str
    seeds: Mapping[str, float]
    assigns: dict[str, list[Assign]] = field(default_factory=dict)
    opaque: dict[str, list[tuple[int, int]]] = field(default_factory=dict)  # name -> [(index, line)]

    @classmethod
    def build(cls, src: Source, branch: str, seeds: Mapping[str, float]) -> "Script":
        script = cls(src, branch, seeds)
        stack: list[tuple[str, bool]] = []  # ("if", branch taken) or ("loop", False)
        n_functions = 0
        for index, st in enumerate(src.stmts):
            word = re.match(r"^(\w+)", st.text)
            kw = word.group(1) if word else ""
            rest = st.text[len(kw):]
            is_keyword = not rest.lstrip().startswith("=")
            if kw == "function" and is_keyword:
                n_functions += 1
                if n_functions > 1:
                    break
                continue
            if kw == "if" and is_keyword:
                stack.append(("if", branch in rest))
                continue
            if kw == "elseif" and stack:
                stack[-1] = ("if", branch in rest)
                continue
            if kw == "else" and stack and rest.strip() == "":
                stack[-1] = ("if", False) if stack[-1][0] == "if" else stack[-1]
                continue
            if kw in ("for", "parfor", "while", "switch", "try") and is_keyword:
                stack.append(("loop", False))
                continue
            if kw in ("case", "otherwise", "catch") and is_keyword:
                continue
            if kw == "end" and rest.strip() == "":
                if stack:
                    stack.pop()
                continue
            if not all(taken for kind, taken in stack if kind == "if"):
                continue
            in_loop = any(kind == "loop" for kind, _t in stack)
            m = re.match(r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)\s*=(?!=)", st.text)
            if m is not None:
                if in_loop:
                    script.opaque.setdefault(m.group(1), []).append((index, st.line))
                else:
                    script.assigns.setdefault(m.group(1), []).append(Assign(m.group(1), st, index, m.end()))
                continue
            m = re.match(r"^([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)\s*[({]", st.text)
            if m is not None and re.search(r"[)}]\s*=(?!=)", st.text):
                script.opaque.setdefault(m.group(1), []).append((index, st.line))
        return script

    def lookup(self, name: str, before: int) -> np.ndarray | None:
        """Value of ``name`` just before statement number ``before``; ``None`` if nothing set it."""
        cands = [a for a in self.assigns.get(name, []) if a.index < before]
        last = cands[-1].index if cands else -1
        for idx, line in self.opaque.get(name, []):
            if last < idx < before:
                raise EvalError(f"'{name}' is set here in a way the importer does not follow (loop, switch or indexed assignment)", line)
        if not cands:
            seed = self.seeds.get(name)
            return None if seed is None else np.array([[seed]])
        a = cands[-1]
        if a.value is None:
            a.value = Evaluator(self, a).run()
        return a.value

    def value(self, name: str) -> tuple[np.ndarray, int] | None:
        """Final value of ``name`` and the line that set it; ``None`` if the script never sets it."""
        if name not in self.assigns and name not in self.opaque:
            return None
        try:
            val = self.lookup(name, len(self.src.stmts) + 1)
        except (EvalError, ParseError) as exc:
            raise self.src.error(exc.msg, exc.line) from None
        assert val is not None
        return val, self.assigns[name][-1].stmt.line


class Evaluator:
    """Recursive-descent evaluation of one right-hand side (numbers, names, [..] matrices, + - * / .* ./ ^ .^ ')."""

    FUNCS = ("ones", "zeros", "eye", "diag", "repmat", "sqrt", "abs", "cos", "sin", "cosd", "sind", "deg2rad")

    def __init__(self, script: Script, assign: Assign) -> None:
        self.script = script
        self.assign = assign
        self.stmt = assign.stmt
        self.cur: Cursor | None = None

    def err(self, msg: str, tok: Tok | None = None) -> EvalError:
        assert self.cur is not None
        t = tok or self.cur.tok
        return EvalError(msg, self.stmt.line_at(t.pos))

    def run(self) -> np.ndarray:
        self.cur = Cursor(self.stmt, tokenize(self.stmt, self.assign.rhs_start))
        val = self.expr(False)
        if self.cur.tok.kind != "end":
            raise self.err(f"unexpected {self.cur.tok.text!r}")
        return val

    def is_op(self, *ops: str) -> bool:
        t = self.cur.tok
        return t.kind == "op" and t.text in ops

    def element_break(self) -> bool:
        """In a matrix, ``[1 -2]`` is two elements: a spaced sign followed directly by its operand."""
        t = self.cur.tok
        return t.space_before and not self.cur.peek().space_before

    def expr(self, in_matrix: bool) -> np.ndarray:
        val = self.term(in_matrix)
        while self.is_op("+", "-"):
            if in_matrix and self.element_break():
                break
            op = self.cur.take().text
            rhs = self.term(in_matrix)
            val = self.binary(val, rhs, op)
        return val

    def term(self, in_matrix: bool) -> np.ndarray:
        val = self.unary(in_matrix)
        while self.is_op("*", "/", ".*", "./"):
            tok = self.cur.take()
            rhs = self.unary(in_matrix)
            if tok.text == "*" and val.size > 1 and rhs.size > 1:
                if val.shape[1] != rhs.shape[0]:
                    raise self.err(f"matrix sizes {val.shape} and {rhs.shape} do not agree for '*'", tok)
                val = val @ rhs
            elif tok.text == "/" and rhs.size > 1:
                raise self.err("division by a matrix is not supported", tok)
            else:
                val = self.binary(val, rhs, "*" if tok.text in ("*", ".*") else "/")
        return val

    def unary(self, in_matrix: bool) -> np.ndarray:
        if self.is_op("-", "+"):
            op = self.cur.take().text
            val = self.unary(in_matrix)
            return -val if op == "-" else val
        return self.power(in_matrix)

    def power(self, in_matrix: bool) -> np.ndarray:
        val = self.postfix(in_matrix)
        while self.is_op("^", ".^"):
            tok = self.cur.take()
            sign = 1.0
            if self.is_op("-", "+"):
                sign = -1.0 if self.cur.take().text == "-" else 1.0
            exp = sign * self.postfix(in_matrix)
            if tok.text == "^" and val.size > 1:
                raise self.err("matrix power is not supported", tok)
            val = self.binary(val, exp, "^")
        return val

    def postfix(self, in_matrix: bool) -> np.ndarray:
        val = self.primary(in_matrix)
        while self.is_op("'", ".'") and not self.cur.tok.space_before:
            self.cur.take()
            val = val.T
        return val

    def binary(self, a: np.ndarray, b: np.ndarray, op: str) -> np.ndarray:
        try:
            with np.errstate(all="raise"):
                if op == "+":
                    return a + b
                if op == "-":
                    return a - b
                if op == "*":
                    return a * b
                if op == "/":
                    return a / b
                return np.power(a, b)
        except (ValueError, FloatingPointError) as exc:
            raise self.err(f"cannot compute '{op}' ({exc})") from None

    def primary(self, in_matrix: bool) -> np.ndarray:
        cur = self.cur
        tok = cur.take()
        if tok.kind == "num":
            return np.array([[float(tok.text)]])
        if tok.kind == "op" and tok.text == "(":
            val = self.expr(False)
            cur.expect_op(")")
            return val
        if tok.kind == "op" and tok.text == "[":
            return self.matrix()
        if tok.kind == "name":
            name = tok.text
            while self.is_op(".") and cur.peek().kind == "name" and not cur.tok.space_before:
                cur.take()
                name += "." + cur.take().text
            if self.is_op("(") and not (in_matrix and cur.tok.space_before):
                if name not in self.FUNCS:
                    raise self.err(f"'{name}(...)' is not a function the importer evaluates", tok)
                cur.take()
                args = [self.expr(False)]
                while self.is_op(","):
                    cur.take()
                    args.append(self.expr(False))
                cur.expect_op(")")
                return self.call(name, args, tok)
            if name in ("true", "false"):
                return np.array([[1.0 if name == "true" else 0.0]])
            val = self.script.lookup(name, self.assign.index)
            if val is None:
                raise self.err(f"'{name}' is not defined before this line", tok)
            return val
        raise self.err(f"unexpected {tok.text or 'end of the statement'!r}", tok)

    def matrix(self) -> np.ndarray:
        cur = self.cur
        rows: list[list[np.ndarray]] = [[]]
        while True:
            if self.is_op("]"):
                cur.take()
                break
            if cur.tok.kind == "end":
                raise self.err("'[' is never closed")
            if self.is_op(";"):
                cur.take()
                rows.append([])
                continue
            if self.is_op(","):
                cur.take()
                continue
            rows[-1].append(self.expr(True))
        try:
            blocks = [np.hstack(r) for r in rows if r]
            return np.vstack(blocks) if blocks else np.zeros((0, 0))
        except ValueError as exc:
            raise self.err(f"matrix rows do not agree in size ({exc})") from None

    def call(self, name: str, args: list[np.ndarray], tok: Tok) -> np.ndarray:
        def ints(vals: list[np.ndarray]) -> list[int]:
            out = []
            for v in vals:
                if v.size != 1 or float(v.flat[0]) != int(v.flat[0]) or v.flat[0] < 0:
                    raise self.err(f"'{name}' needs non-negative integer sizes", tok)
                out.append(int(v.flat[0]))
            return out

        if name in ("ones", "zeros", "eye"):
            dims = ints(args)
            shape = (dims[0], dims[0]) if len(dims) == 1 else tuple(dims[:2])
            return {"ones": np.ones, "zeros": np.zeros}[name](shape) if name != "eye" else np.eye(*shape)
        if name == "diag":
            v = args[0]
            return np.diag(v.ravel()) if 1 in v.shape else np.diag(v).reshape(-1, 1)
        if name == "repmat":
            reps = ints(args[1:])
            return np.tile(args[0], (reps[0], reps[0]) if len(reps) == 1 else tuple(reps[:2]))
        x = args[0]
        funcs: dict[str, Callable[[np.ndarray], np.ndarray]] = {
            "sqrt": np.sqrt, "abs": np.abs, "cos": np.cos, "sin": np.sin,
            "cosd": lambda a: np.cos(np.deg2rad(a)), "sind": lambda a: np.sin(np.deg2rad(a)), "deg2rad": np.deg2rad,
        }
        return funcs[name](x)


def shaped(val: np.ndarray, shape: tuple[int, ...]) -> Any:
    """Convert a 2-D MATLAB value to the JSON shape wanted, or ``None`` if it does not have it."""
    if shape == ():
        return float(val.flat[0]) if val.size == 1 else None
    if len(shape) == 1:
        return [float(x) for x in val.ravel()] if (1 in val.shape and val.size == shape[0]) else None
    return [[float(x) for x in row] for row in val] if val.shape == shape else None


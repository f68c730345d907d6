"""A small restricted expression language for guards and assignments.

Expressions are parsed with Python's `ast` module and accepted only if every node is in a short
whitelist (integers, booleans, quoted enum values, names, `and`/`or`/`not`, comparisons,
`+ - * // %`, unary minus, and `a if c else b`). Nothing is ever passed to `eval`: the checked tree
is evaluated by a tiny interpreter. Values are `bool`, `int` or `str` (an enum value).
"""

from __future__ import annotations

import ast
import operator
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from textio.errors import did_you_mean, quote


class ExprError(Exception):
    """A syntax or type error inside one expression, with a column offset into the text."""

    def __init__(self, message: str, offset: int = 0, hint: str = "") -> None:
        super().__init__(message)
        self.message = message
        self.offset = offset
        self.hint = hint


@dataclass(frozen=True)
class Type:
    """bool, int, or an enum with its values."""

    kind: str  # "bool" | "int" | "enum"
    values: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"enum{{{', '.join(self.values)}}}" if self.kind == "enum" else self.kind


BOOL = Type("bool")
INT = Type("int")

Env = Mapping[str, object]
Evaluator = Callable[[Env], object]

_CMP = {
    ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt,
    ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
}
_ARITH = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod,
}


@dataclass(frozen=True)
class Expr:
    """A checked expression: its source text, its type and its evaluator."""

    text: str
    type: Type
    names: frozenset[str]
    evaluate: Evaluator


MAX_DEPTH = 200  # nested subexpressions (parsing, checking and evaluating recurse as deep)


def parse_bounded(src: str) -> ast.Expression:
    """`ast.parse(src, mode="eval")`, with a syntax error, or a tree nested deeper than
    MAX_DEPTH (Python's parser and the evaluators recurse), as an ExprError."""
    # One line (a line break is a space, as YAML folds them), so that every offset counts
    # from the start of the text.
    src = src.replace("\r", " ").replace("\n", " ")
    if "#" in src:  # Python would read the rest as a comment: "k == 0 # and false" is k == 0
        raise ExprError("'#' is not part of the expression language (Python would drop the "
                        "rest of the text as a comment)", len(src[:src.index("#")].encode()),
                        hint="remove it; YAML comments go outside quoted or plain values")
    try:
        tree = ast.parse(src, mode="eval")
    except SyntaxError as exc:
        msg = exc.msg
        if "int_max_str_digits" in msg or "Exceeds the limit" in msg:
            msg = "an integer literal has too many digits"
        # ExprError offsets are UTF-8 bytes, as ast's col_offset (a SyntaxError's are characters)
        chars = min(max((exc.offset or 1) - 1, 0), len(src))
        raise ExprError(f"syntax error: {quote(msg, 200)}", len(src[:chars].encode("utf-8"))
                        ) from None
    except (RecursionError, MemoryError):
        tree = None
    stack = [] if tree is None else [(tree.body, 1)]
    while stack:  # depth counts subexpressions, not operators or contexts
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            tree = None
            break
        stack.extend((child, depth + isinstance(child, ast.expr))
                     for child in ast.iter_child_nodes(node))
    if tree is None:
        raise ExprError(f"the expression is nested more than {MAX_DEPTH} levels deep",
                        hint="split it, e.g. into several invariants or guards")
    return tree


def compile_expr(text: str, scope: Mapping[str, Type],
                 constants: Mapping[str, int] | None = None) -> Expr:
    """Parse and type-check `text` against the names in `scope` (name → Type) and the
    integer `constants` (the protocol's parameters: their values are part of the evaluator,
    so that every reader of the compiled expression sees the same number)."""
    src = str(text).strip()
    if src == "":
        raise ExprError("empty expression")
    tree = parse_bounded(src)
    checker = Checker(scope, constants)
    try:
        typ, ev = checker.visit(tree.body)
    except RecursionError:  # pragma: no cover - parse_bounded keeps the depth far below
        raise ExprError(f"the expression is nested more than {MAX_DEPTH} levels deep") from None
    return Expr(src, typ, frozenset(checker.used), ev)


class Checker:
    def __init__(self, scope: Mapping[str, Type],
                 constants: Mapping[str, int] | None = None) -> None:
        self.scope = scope
        self.constants = constants or {}
        self.used: set[str] = set()
        self.enum_values = {v for t in scope.values() if t.kind == "enum" for v in t.values}

    def visit(self, node: ast.expr) -> tuple[Type, Evaluator]:
        method = getattr(self, "visit_" + type(node).__name__, None)
        if method is None:
            raise ExprError(f"'{ast.unparse(node)}' is not allowed in an expression",
                            node.col_offset,
                            "allowed: names, integers, true/false, 'enum values', and/or/not, "
                            "comparisons, + - * // %, x if c else y")
        return method(node)

    def visit_Constant(self, node: ast.Constant) -> tuple[Type, Evaluator]:
        v = node.value
        if isinstance(v, bool):
            return BOOL, lambda env, v=v: v
        if isinstance(v, int):
            return INT, lambda env, v=v: v
        if isinstance(v, str):
            return Type("enum", (v,)), lambda env, v=v: v
        raise ExprError(f"constant {v!r} is not a bool, an integer or an enum value",
                        node.col_offset)

    def visit_Name(self, node: ast.Name) -> tuple[Type, Evaluator]:
        name = node.id
        if name in ("true", "True"):
            return BOOL, lambda env: True
        if name in ("false", "False"):
            return BOOL, lambda env: False
        if name in self.scope:
            self.used.add(name)
            return self.scope[name], lambda env, n=name: env[n]
        if name in self.constants:
            return INT, lambda env, v=self.constants[name]: v
        if name in self.enum_values:
            return Type("enum", (name,)), lambda env, v=name: v
        raise ExprError(f"unknown name '{name}'", node.col_offset,
                        did_you_mean(name, list(self.scope) + list(self.constants)
                                     + sorted(self.enum_values)))

    def visit_BoolOp(self, node: ast.BoolOp) -> tuple[Type, Evaluator]:
        parts = [self.expect(v, BOOL) for v in node.values]
        return BOOL, self.make_boolop(isinstance(node.op, ast.And), parts)

    # How the checked operators evaluate: scalars, lazily, here (guards and assignments);
    # `fsmspec.lang.invariants` evaluates the same checked trees over whole arrays of states.
    @staticmethod
    def make_boolop(conj: bool, parts: list[Evaluator]) -> Evaluator:
        if conj:
            return lambda env: all(p(env) for p in parts)
        return lambda env: any(p(env) for p in parts)

    @staticmethod
    def make_not(inner: Evaluator) -> Evaluator:
        return lambda env: not inner(env)

    @staticmethod
    def make_divide(op: Callable, left: Evaluator, right: Evaluator) -> Evaluator:
        def safe(env: Env) -> object:
            r = right(env)
            if r == 0:
                raise ZeroDivisionError("division by zero in expression")
            return op(left(env), r)
        return safe

    @staticmethod
    def make_arith(op: Callable, left: Evaluator, right: Evaluator) -> Evaluator:
        return lambda env: op(left(env), right(env))

    @staticmethod
    def make_negate(inner: Evaluator) -> Evaluator:
        return lambda env: -inner(env)  # type: ignore[operator]

    @staticmethod
    def make_compare(ops: list[Callable], fns: list[Evaluator]) -> Evaluator:
        def cmp(env: Env) -> bool:
            values = [f(env) for f in fns]
            return all(op(a, b) for op, a, b in zip(ops, values, values[1:], strict=False))
        return cmp

    @staticmethod
    def make_ifexp(cond: Evaluator, yes: Evaluator, no: Evaluator) -> Evaluator:
        return lambda env: yes(env) if cond(env) else no(env)

    def visit_UnaryOp(self, node: ast.UnaryOp) -> tuple[Type, Evaluator]:
        if isinstance(node.op, ast.Not):
            return BOOL, self.make_not(self.expect(node.operand, BOOL))
        if isinstance(node.op, ast.USub):
            return INT, self.make_negate(self.expect(node.operand, INT))
        raise ExprError("only 'not' and unary '-' are allowed", node.col_offset)

    def visit_BinOp(self, node: ast.BinOp) -> tuple[Type, Evaluator]:
        op = _ARITH.get(type(node.op))
        if op is None:
            raise ExprError(f"operator in '{ast.unparse(node)}' is not allowed",
                            node.col_offset, "allowed arithmetic: + - * // %")
        left = self.expect(node.left, INT)
        right = self.expect(node.right, INT)
        if op in (operator.floordiv, operator.mod):
            return INT, self.make_divide(op, left, right)
        return INT, self.make_arith(op, left, right)

    def visit_Compare(self, node: ast.Compare) -> tuple[Type, Evaluator]:
        operands = [node.left, *node.comparators]
        typed = [self.visit(o) for o in operands]
        evs = []
        for (op_node, (lt, _), (rt, _), rnode) in zip(
            node.ops, typed, typed[1:], operands[1:], strict=False
        ):
            op = _CMP.get(type(op_node))
            if op is None:
                raise ExprError("only == != < <= > >= comparisons are allowed", rnode.col_offset)
            if not _comparable(lt, rt):
                raise ExprError(f"cannot compare {lt} with {rt}", rnode.col_offset,
                                _enum_hint(lt, rt))
            if op not in (operator.eq, operator.ne) and (lt.kind != "int" or rt.kind != "int"):
                raise ExprError(f"ordering comparison needs integers, got {lt} and {rt}",
                                rnode.col_offset)
            evs.append(op)
        return BOOL, self.make_compare(evs, [f for _, f in typed])

    def visit_IfExp(self, node: ast.IfExp) -> tuple[Type, Evaluator]:
        cond = self.expect(node.test, BOOL)
        bt, bf = self.visit(node.body)
        ot, of = self.visit(node.orelse)
        if bt.kind == "enum" and ot.kind == "enum":
            # the union: 'lo' if c else 'hi' is an enum{lo, hi}; uses check subsets of it
            typ = Type("enum", tuple(dict.fromkeys(bt.values + ot.values)))
        elif bt.kind != ot.kind:
            raise ExprError(f"branches have different types {bt} and {ot}", node.col_offset)
        else:
            typ = bt
        return typ, self.make_ifexp(cond, bf, of)

    def expect(self, node: ast.expr, want: Type) -> Evaluator:
        typ, ev = self.visit(node)
        if typ.kind != want.kind:
            raise ExprError(f"'{ast.unparse(node)}' is {typ}, expected {want}", node.col_offset)
        return ev


def _comparable(a: Type, b: Type) -> bool:
    if a.kind != b.kind:
        return False
    if a.kind == "enum":
        small, big = sorted((a, b), key=lambda t: len(t.values))
        return set(small.values) <= set(big.values)
    return True


def _enum_hint(a: Type, b: Type) -> str:
    if a.kind == "enum" and b.kind == "enum":
        return f"allowed values: {', '.join(max(a, b, key=lambda t: len(t.values)).values)}"
    return ""


def assignable(value_type: Type, target: Type) -> bool:
    """Whether an expression of `value_type` may be assigned to a variable of type `target`."""
    if value_type.kind != target.kind:
        return False
    if target.kind == "enum":
        return set(value_type.values) <= set(target.values)
    return True

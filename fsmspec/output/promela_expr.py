"""Expressions in Promela for `fsmspec.output.promela`: guards and assignments (`Expr`), invariants
with
their quantifiers expanded over the topology (`InvariantExpr`), and the helpers both use.

Arithmetic keeps Python's meaning: `//` and `%` go through the FDIV and FMOD macros of the
export's prelude (floor division; a zero divisor gives 0, where fsmspec reports a violation).
"""

from __future__ import annotations

import ast
import re
from typing import TYPE_CHECKING

from fsmspec.lang.expr import INT, compile_expr

if TYPE_CHECKING:
    from fsmspec.output.promela import Exporter


def ident(text: str) -> str:
    return re.sub(r"\W", "_", str(text))


class Expr:
    """Translate a checked fsmspec expression (its text) into a Promela expression."""

    def __init__(self, names: dict[str, str], enum_ids: dict[str, int]) -> None:
        self.names = names
        self.enum_ids = enum_ids

    def __call__(self, text: str) -> str:
        return self.visit(ast.parse(str(text).strip(), mode="eval").body)

    def visit(self, n: ast.expr) -> str:  # noqa: PLR0911, PLR0912
        if isinstance(n, ast.Constant):
            if isinstance(n.value, bool):
                return "true" if n.value else "false"
            if isinstance(n.value, int):
                return str(n.value)
            return str(self.enum_ids[n.value])
        if isinstance(n, ast.Name):
            if n.id in ("true", "True"):
                return "true"
            if n.id in ("false", "False"):
                return "false"
            if n.id in self.names:
                return self.names[n.id]
            return str(self.enum_ids[n.id])
        if isinstance(n, ast.BoolOp):
            op = " && " if isinstance(n.op, ast.And) else " || "
            return "(" + op.join(self.visit(v) for v in n.values) + ")"
        if isinstance(n, ast.UnaryOp):
            return unop(n.op, self.visit(n.operand))
        if isinstance(n, ast.BinOp):
            return binop(n.op, self.visit(n.left), self.visit(n.right))
        if isinstance(n, ast.Compare):
            ops = {ast.Eq: "==", ast.NotEq: "!=", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">",
                   ast.GtE: ">="}
            items = [self.visit(x) for x in [n.left, *n.comparators]]
            parts = [f"({a} {ops[type(o)]} {b})"
                     for o, a, b in zip(n.ops, items, items[1:], strict=False)]
            return "(" + " && ".join(parts) + ")"
        if isinstance(n, ast.IfExp):
            return f"({self.visit(n.test)} -> {self.visit(n.body)} : {self.visit(n.orelse)})"
        raise ValueError(f"cannot translate {ast.unparse(n)!r}")


def unop(op: ast.unaryop, a: str) -> str:
    """`not` and unary minus in Promela."""
    return f"(!{a})" if isinstance(op, ast.Not) else f"(-{a})"


def binop(op: ast.operator, a: str, b: str) -> str:
    """Arithmetic in Promela; // and % through macros with Python's (floor) meaning."""
    if isinstance(op, ast.FloorDiv):
        return f"FDIV({a}, {b})"
    if isinstance(op, ast.Mod):
        return f"FMOD({a}, {b})"
    return f"({a} {({ast.Add: '+', ast.Sub: '-', ast.Mult: '*'})[type(op)]} {b})"


def conj(parts: list[str]) -> str:
    parts = [p for p in parts if p and p != "true"]
    return " && ".join(f"({p})" for p in parts) if parts else "true"


class InvariantExpr:
    """Translate one instance of an invariant (`fsmspec.lang.invariants`) into Promela, with its
    quantifiers expanded over the topology and its state readers mapped to the globals."""

    def __init__(self, ex: Exporter) -> None:
        self.ex, self.net = ex, ex.net

    def invariant(self, text: str) -> str:
        return self.visit(ast.parse(text, mode="eval").body,
                          {"N": self.net.n, **self.net.protocol.constants})

    @staticmethod
    def static(n: ast.expr, env: dict) -> int:
        """A vehicle argument or quantifier condition (checked: over bound names only)."""
        return compile_expr(ast.unparse(n), {k: INT for k in env}).evaluate(env)  # type: ignore

    def machine(self, n: ast.Call, env: dict) -> int:
        args = [self.static(a, env) for a in n.args]
        key = (n.func.id, args[0], args[1] if len(args) > 1 else None)  # type: ignore
        return self.net.machine_of[key]

    def is_machine(self, n: ast.expr) -> bool:
        return isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and \
            n.func.id in {t.name for t in self.net.protocol.templates}

    def value(self, n: ast.expr, env: dict, states: list[str] | None) -> str:
        """A constant compared with a machine's control state (state index) or an enum."""
        name = n.value if isinstance(n, ast.Constant) else getattr(n, "id", None)
        if states is not None and isinstance(name, str) and name in states:
            return str(states.index(name))
        return self.visit(n, env)

    def domain(self, gen: ast.GeneratorExp, env: dict) -> list[dict]:
        envs = [dict(env)]
        for comp in gen.generators:
            name = comp.target.id  # type: ignore[attr-defined]
            new = []
            for e in envs:
                it = comp.iter
                dom = range(self.net.n) if isinstance(it, ast.Name) else \
                    self.net.neighbours[self.static(it.args[0], e)]  # type: ignore[attr-defined]
                for v in dom:
                    e2 = {**e, name: v}
                    if all(self.static(c, e2) for c in comp.ifs):
                        new.append(e2)
            envs = new
        return envs

    def visit(self, n: ast.expr, env: dict) -> str:  # noqa: PLR0911, PLR0912
        if self.is_machine(n):
            return f"st_{self.machine(n, env)}"  # type: ignore[arg-type]
        if isinstance(n, ast.Attribute):
            return self.ex.var(self.machine(n.value, env), n.attr)  # type: ignore[arg-type]
        if isinstance(n, ast.Name) and n.id in env:
            return str(env[n.id])
        if isinstance(n, ast.Call):
            f = n.func.id  # type: ignore[attr-defined]
            if f == "implies":
                return f"(!{self.visit(n.args[0], env)} || {self.visit(n.args[1], env)})"
            if f == "owns":
                k = self.machine(n.args[0], env)  # type: ignore[arg-type]
                v = self.net.machines[k].vehicle
                return f"({self.ex.own(v, n.args[1].id)} == {k + 1})"  # type: ignore[attr-defined]
            if f == "queued":
                i, j = (self.static(a, env) for a in n.args[1:])
                return f"len({self.ex.queue(n.args[0].id, i, j)})"  # type: ignore[attr-defined]
            gen = n.args[0]
            terms = [self.visit(gen.elt, e) for e in self.domain(gen, env)]  # type: ignore
            if f == "sum":
                return "(" + " + ".join(f"({t} -> 1 : 0)" if self._is_bool(gen.elt) else t
                                        for t in terms) + ")" if terms else "0"
            if not terms:
                return "true" if f == "all" else "false"
            return "(" + (" && " if f == "all" else " || ").join(terms) + ")"
        if isinstance(n, ast.Compare):
            operands = [n.left, *n.comparators]
            k = next((k for k, o in enumerate(operands) if isinstance(o, ast.IfExp)), None)
            if k is not None:  # op(c ? a : b, x) is c ? op(a, x) : op(b, x): states stay typed
                pick = operands[k]

                def branch(o: ast.expr) -> ast.Compare:
                    new = [*operands[:k], o, *operands[k + 1:]]
                    return ast.Compare(new[0], n.ops, new[1:])
                return (f"({self.visit(pick.test, env)} -> "  # type: ignore[attr-defined]
                        f"{self.visit(branch(pick.body), env)} : "  # type: ignore[attr-defined]
                        f"{self.visit(branch(pick.orelse), env)})")  # type: ignore[attr-defined]
            left = n.left
            states = self._states(left) or self._states(n.comparators[0])
            if isinstance(n.ops[0], ast.In | ast.NotIn):
                a = self.visit(left, env)
                opts = " || ".join(f"({a} == {self.value(e, env, states)})"
                                   for e in n.comparators[0].elts)  # type: ignore[attr-defined]
                return f"(!({opts}))" if isinstance(n.ops[0], ast.NotIn) else f"({opts})"
            ops = {ast.Eq: "==", ast.NotEq: "!=", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">",
                   ast.GtE: ">="}
            items = [self.value(x, env, states) for x in [left, *n.comparators]]
            return "(" + " && ".join(f"({a} {ops[type(o)]} {b})" for o, a, b in
                                     zip(n.ops, items, items[1:], strict=False)) + ")"
        if isinstance(n, ast.BoolOp):
            op = " && " if isinstance(n.op, ast.And) else " || "
            return "(" + op.join(self.visit(v, env) for v in n.values) + ")"
        if isinstance(n, ast.UnaryOp):  # operands may read machines: translated here
            return unop(n.op, self.visit(n.operand, env))
        if isinstance(n, ast.BinOp):
            return binop(n.op, self.visit(n.left, env), self.visit(n.right, env))
        if isinstance(n, ast.IfExp):
            return (f"({self.visit(n.test, env)} -> {self.visit(n.body, env)} : "
                    f"{self.visit(n.orelse, env)})")
        if isinstance(n, ast.Constant | ast.Name):
            names = {"N": str(self.net.n)} | {k: str(v) for k, v in env.items()}
            return Expr(names, self.ex.enum_ids).visit(n)  # type: ignore[arg-type]
        raise ValueError(f"cannot translate {ast.unparse(n)!r}")

    def _states(self, n: ast.expr) -> list[str] | None:
        if self.is_machine(n):
            t = self.net.protocol.template(n.func.id)  # type: ignore[attr-defined]
            return [s.name for s in t.states]
        return None

    def _is_bool(self, n: ast.expr) -> bool:
        return isinstance(n, ast.Compare | ast.BoolOp) or (
            isinstance(n, ast.UnaryOp) and isinstance(n.op, ast.Not)) or (
            isinstance(n, ast.Call) and getattr(n.func, "id", "") in ("owns", "implies", "all",
                                                                       "any"))

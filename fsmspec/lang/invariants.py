"""Invariants: boolean expressions over the global state, declared in a protocol file.

An invariant extends the guard language (`fsmspec.lang.expr`) with readers of the global state and
bounded quantifiers over the vehicles of the topology:

    link(i, j)                 control state of the per-link machine `link` on vehicle i for peer j
    ctrl(i)                    control state of the per-vehicle machine `ctrl` on vehicle i
    link(i, j).retries         a variable of that machine
    owns(link(i, j), modem)    whether that machine holds vehicle i's resource `modem`
    queued(acoustic, i, j)     number of messages in the FIFO queue i -> j of channel `acoustic`
    x in ('A', 'B')            membership (also `not in`)
    implies(a, b)              not a or b
    all(e for i in vehicles for j in neighbours(i) if c), any(...), sum(...)   bounded quantifiers
    N                          the number of vehicles

Machine and queue arguments may use only quantified names, N and integers, so every instance of
an invariant reads a fixed set of state slots. `compile_invariants` splits an invariant into its
conjuncts (top-level `and` and `all(...)` are split per binding) and compiles each into a truth
table over the slots it reads; the checker looks each state up in these tables (one int32 array,
`holds`), so checking costs a few array reads per state.
"""

from __future__ import annotations

import ast
import functools
import math
import operator
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

from fsmspec.lang.exact_ints import SAFE, exact, magnitude
from fsmspec.lang.expr import BOOL, INT, Checker, Env, Evaluator, ExprError, Type, parse_bounded
from fsmspec.lang.model import INVARIANT_FUNCS, Channel, InvariantDecl, Template
from textio.errors import Collector, did_you_mean, quote
from textio.lazy import LazyModule

# numpy runs in the evaluators only, numba in `holds`: parsing a protocol loads neither
np = LazyModule("numpy", globals(), "np")

MAX_TABLE = 1 << 22  # entries of one conjunct's truth table (4 M: 16 MiB of int32)


@dataclass(frozen=True)
class Context:
    """What an invariant may name: templates (per, states, variable types), resources, FIFOs."""

    templates: Mapping[str, tuple[str, tuple[str, ...], Mapping[str, Type]]]
    resources: tuple[str, ...]
    fifos: tuple[str, ...]
    constants: Mapping[str, int] = field(default_factory=dict)  # the int parameters

    @staticmethod
    def of(templates: Iterable[Template], resources: tuple[str, ...],
           channels: Iterable[Channel], constants: Mapping[str, int] | None = None) -> Context:
        return Context(
            {t.name: (t.per, tuple(s.name for s in t.states), {d.name: d.type for d in t.variables})
             for t in templates},
            resources, tuple(c.name for c in channels if c.kind == "fifo"), dict(constants or {}))


class _Reader:
    """The states seen by an invariant's evaluator: each slot's value, a number or an array
    (one axis per slot read, so that an evaluation gives a whole truth table); `reads`
    collects the slots it touched."""

    def __init__(self, net, state: Mapping[int, object]) -> None:
        self.net, self.state = net, state
        self.reads: set[int] = set()

    def machine(self, template: str, i: int, j: int | None) -> int:
        m = self.net.machine_of.get((template, i, j))
        if m is None:
            where = f"({i})" if j is None else f"({i}, {j})"
            raise ExprError(f"there is no machine {template}{where}")
        return m

    def slot(self, slot: int) -> object:
        self.reads.add(slot)
        return self.state.get(slot, 0)


class _InvChecker(Checker):
    """The guard-language checker with state readers and quantifiers (see the module doc)."""

    def __init__(self, scope: Mapping[str, Type], ctx: Context, bound: frozenset[str]) -> None:
        super().__init__(scope, ctx.constants)
        self.ctx, self.bound = ctx, bound
        for _, states, _ in ctx.templates.values():
            self.enum_values |= set(states)

    def child(self, extra: list[str]) -> _InvChecker:
        scope = {**self.scope, **{n: INT for n in extra}}
        return _InvChecker(scope, self.ctx, self.bound | set(extra))

    # Evaluation over arrays (see `_Reader`): every operand is evaluated (so one evaluation
    # finds all the slots read), elementwise with numpy; a division by zero is not raised but
    # noted in env["__z__"] (the combinations where it happens count as violations).
    @staticmethod
    def make_boolop(conj: bool, parts: list[Evaluator]) -> Evaluator:
        if conj:
            return lambda env: _all([p(env) for p in parts])
        return lambda env: _any([p(env) for p in parts])

    @staticmethod
    def make_not(inner: Evaluator) -> Evaluator:
        return lambda env: np.logical_not(inner(env))

    # Integers are exact, as in Python: where an operation could pass int64, its operands
    # become arrays of Python ints (`_exact`).
    @staticmethod
    def make_divide(op: Callable, left: Evaluator, right: Evaluator) -> Evaluator:
        def safe(env: Env) -> object:
            a, b = exact(left(env), right(env), bound=max)
            zero = np.equal(b, 0)
            env["__z__"].append(zero)  # type: ignore[attr-defined]
            return op(a, np.where(zero, 1, b) if isinstance(b, np.ndarray) else (b or 1))
        return safe

    @staticmethod
    def make_arith(op: Callable, left: Evaluator, right: Evaluator) -> Evaluator:
        bound = operator.mul if op is operator.mul else operator.add
        return lambda env: op(*exact(left(env), right(env), bound=bound))

    @staticmethod
    def make_negate(inner: Evaluator) -> Evaluator:
        return lambda env: -exact(inner(env), 0, bound=max)[0]

    @staticmethod
    def make_compare(ops: list[Callable], fns: list[Evaluator]) -> Evaluator:
        def cmp(env: Env) -> object:
            values = exact(*(f(env) for f in fns), bound=max)
            return _all([op(a, b) for op, a, b in zip(ops, values, values[1:], strict=False)])
        return cmp

    @staticmethod
    def make_ifexp(cond: Evaluator, yes: Evaluator, no: Evaluator) -> Evaluator:
        def choose(env: Env) -> object:
            c = cond(env)
            a, b = yes(env), no(env)
            if max(magnitude(a), magnitude(b)) >= SAFE:
                a, b = np.asarray(a, dtype=object), np.asarray(b, dtype=object)
            return np.where(c, a, b)
        return choose

    def _static(self, node: ast.expr, want: Type = INT) -> Evaluator:
        """A vehicle-id argument or a quantifier's `if`: an expression over quantified names,
        N and integers only, so that it does not depend on the state."""
        plain = Checker({n: INT for n in self.bound | {"N"}})
        try:
            typ, ev = plain.visit(node)
        except ExprError as exc:
            raise ExprError(f"{exc.message} (vehicle arguments and quantifier conditions may "
                            "use only quantified names, N and integers)", exc.offset,
                            exc.hint) from None
        if typ.kind != want.kind:
            what = "a vehicle id (int)" if want.kind == "int" else "a condition (bool)"
            raise ExprError(f"'{ast.unparse(node)}' is {typ}, expected {what}", node.col_offset)

        def static(env: Env) -> object:
            try:
                return ev(env)
            except ZeroDivisionError:
                raise ExprError(f"division by zero in '{quote(ast.unparse(node))}' "
                                f"(N = {env.get('N')})", node.col_offset) from None
        return static

    def _name_arg(self, node: ast.expr, known: tuple[str, ...], what: str) -> str:
        if not isinstance(node, ast.Name) or node.id not in known:
            text = ast.unparse(node)
            raise ExprError(f"'{text}' is not {what}", node.col_offset,
                            did_you_mean(text, known) or (f"expected one of: {', '.join(known)}"
                                                          if known else "none is declared"))
        return node.id

    def _machine(self, node: ast.Call) -> Evaluator:
        """A call `template(i[, j])`: evaluates to the machine's index."""
        name = node.func.id  # type: ignore[attr-defined]
        per = self.ctx.templates[name][0]
        want = 2 if per == "link" else 1
        if len(node.args) != want or node.keywords:
            shape = f"{name}(i, j) for a per-link template" if want == 2 else \
                f"{name}(i) for a per-vehicle template"
            raise ExprError(f"'{ast.unparse(node)}' needs {want} vehicle argument"
                            f"{'s' if want > 1 else ''}", node.col_offset, f"write {shape}")
        args = [self._static(a) for a in node.args]
        if want == 2:
            return lambda env: env["__r__"].machine(name, args[0](env), args[1](env))
        return lambda env: env["__r__"].machine(name, args[0](env), None)

    def visit_Call(self, node: ast.Call) -> tuple[Type, Evaluator]:
        if not isinstance(node.func, ast.Name):
            raise ExprError(f"'{ast.unparse(node.func)}' cannot be called", node.col_offset)
        fname = node.func.id
        if fname in self.ctx.templates:
            mach = self._machine(node)
            states = self.ctx.templates[fname][1]

            def control(env: Env) -> object:
                r: _Reader = env["__r__"]  # type: ignore[assignment]
                m = mach(env)
                mi = r.net.machine_info[m]
                return np.asarray(mi.controls)[mi.split(r.slot(m))[0]]
            return Type("enum", states), control
        if fname not in INVARIANT_FUNCS:
            raise ExprError(f"unknown function '{fname}'", node.col_offset,
                            did_you_mean(fname, list(self.ctx.templates) + list(INVARIANT_FUNCS))
                            or "call a template, owns, queued, implies, all, any or sum")
        if fname in ("all", "any", "sum"):
            return self._quantifier(node, fname)
        if fname == "implies":
            if len(node.args) != 2:
                raise ExprError("implies takes two arguments: implies(a, b)", node.col_offset)
            a, b = (self.expect(x, BOOL) for x in node.args)
            return BOOL, lambda env: np.logical_or(np.logical_not(a(env)), b(env))
        if fname == "owns":
            if len(node.args) != 2 or not _is_machine_call(node.args[0], self.ctx):
                raise ExprError("owns takes a machine and a resource: owns(link(i, j), modem)",
                                node.col_offset)
            mach = self._machine(node.args[0])  # type: ignore[arg-type]
            res = self._name_arg(node.args[1], self.ctx.resources, "a declared resource")

            def owns(env: Env) -> object:
                r: _Reader = env["__r__"]  # type: ignore[assignment]
                m = mach(env)
                slot = r.net.resource_slot[(r.net.machines[m].vehicle, res)]
                return np.equal(r.slot(slot), m + 1)
            return BOOL, owns
        # queued(channel, i, j)
        if len(node.args) != 3:
            raise ExprError("queued takes a FIFO channel and two vehicles: queued(acoustic, i, j)",
                            node.col_offset)
        chan = self._name_arg(node.args[0], self.ctx.fifos, "a FIFO channel")
        src, dst = (self._static(a) for a in node.args[1:])

        def queued(env: Env) -> object:
            r: _Reader = env["__r__"]  # type: ignore[assignment]
            i, j = src(env), dst(env)
            slot = r.net.queue_slot.get((chan, i, j))
            if slot is None:
                raise ExprError(f"there is no queue {chan} {i} -> {j}")
            lengths = [len(c) for c in r.net.queue_contents[r.net.channel_id[chan]]]
            return np.asarray(lengths, np.int64)[r.slot(slot)]
        return INT, queued

    def visit_Attribute(self, node: ast.Attribute) -> tuple[Type, Evaluator]:
        if not _is_machine_call(node.value, self.ctx):
            raise ExprError(f"'{ast.unparse(node)}': only a machine's variables can be read, "
                            "as template(i, j).variable", node.col_offset)
        tname = node.value.func.id  # type: ignore[attr-defined]
        types = self.ctx.templates[tname][2]
        if node.attr not in types:
            raise ExprError(f"template '{tname}' has no variable '{node.attr}'", node.col_offset,
                            did_you_mean(node.attr, types) or
                            f"its variables: {', '.join(types) or 'none'}")
        mach = self._machine(node.value)  # type: ignore[arg-type]
        var = node.attr

        def read(env: Env) -> object:
            r: _Reader = env["__r__"]  # type: ignore[assignment]
            m = mach(env)
            mi = r.net.machine_info[m]
            return np.asarray([v[var] for v in mi.valuation_list])[mi.split(r.slot(m))[1]]
        return types[var], read

    def _quantifier(self, node: ast.Call, fname: str) -> tuple[Type, Evaluator]:
        gen = node.args[0] if len(node.args) == 1 else None
        if not isinstance(gen, ast.GeneratorExp):
            raise ExprError(f"{fname} takes one generator: {fname}(e for i in vehicles)",
                            node.col_offset)
        body, domains = self._generator(gen)
        if fname == "sum":
            typ, inner = body.visit(gen.elt)
            if typ.kind not in ("int", "bool"):
                raise ExprError(f"sum needs int or bool terms, got {typ}", gen.elt.col_offset)

            def total(env: Env) -> object:
                acc: object = 0
                for e in domains(env):
                    term = inner(e)
                    if isinstance(term, np.ndarray) and term.dtype == bool:
                        term = term.astype(np.int64)
                    elif isinstance(term, bool | np.bool_):
                        term = int(term)
                    acc = operator.add(*exact(acc, term, bound=operator.add))
                return acc
            return INT, total
        inner = body.expect(gen.elt, BOOL)
        if fname == "all":
            return BOOL, lambda env: _all([inner(e) for e in domains(env)])
        return BOOL, lambda env: _any([inner(e) for e in domains(env)])

    def _generator(self, gen: ast.GeneratorExp):
        """The checker for the body and a function listing the environments of the bindings."""
        checker: _InvChecker = self
        steps: list[tuple[str, Callable[[Env], list[int]], list[Evaluator]]] = []
        sizes: list[Callable[[Env], int]] = []  # at most how many values each name takes
        for comp in gen.generators:
            if not isinstance(comp.target, ast.Name) or comp.is_async:
                raise ExprError("bind one name per 'for': for i in vehicles",
                                comp.target.col_offset)
            name = comp.target.id
            if name in checker.scope:
                raise ExprError(f"'{name}' is already bound", comp.target.col_offset)
            it = comp.iter
            if isinstance(it, ast.Name) and it.id == "vehicles":
                def dom(env: Env) -> list[int]:
                    return list(range(env["N"]))  # type: ignore[arg-type]
                sizes.append(lambda env: env["N"])  # type: ignore[arg-type,return-value]
            elif (isinstance(it, ast.Call) and isinstance(it.func, ast.Name)
                  and it.func.id == "neighbours" and len(it.args) == 1):
                of = checker._static(it.args[0])

                def dom(env: Env, of=of) -> list[int]:
                    return list(env["__r__"].net.neighbours.get(of(env), ()))  # type: ignore
                sizes.append(_max_degree)
            else:
                raise ExprError(f"'{ast.unparse(it)}': quantify over vehicles or neighbours(i)",
                                it.col_offset)
            checker = checker.child([name])
            conds = [checker._static(c, BOOL) for c in comp.ifs]
            steps.append((name, dom, conds))

        def domains(env: Env) -> list[Env]:
            _count_bindings(env, [size(env) for size in sizes], gen)
            envs = [dict(env)]
            for name, dom, conds in steps:
                envs = [{**e, name: v} for e in envs for v in dom(e)]
                envs = [e for e in envs if all(c(e) for c in conds)]
                _spend_bindings(env, len(envs))
            return envs
        return checker, domains

    def visit_Compare(self, node: ast.Compare) -> tuple[Type, Evaluator]:
        if len(node.ops) == 1 and isinstance(node.ops[0], ast.In | ast.NotIn):
            lt, left = self.visit(node.left)
            seq = node.comparators[0]
            if not isinstance(seq, ast.Tuple | ast.List):
                raise ExprError("'in' needs a list of values: x in ('A', 'B')",
                                seq.col_offset)
            items = [self.visit(e) for e in seq.elts]
            for (t, _), e in zip(items, seq.elts, strict=True):
                same = t.kind == lt.kind
                if not (same and (t.kind != "enum" or set(t.values) <= set(lt.values))):
                    raise ExprError(f"'{ast.unparse(e)}' is not a value of {lt}", e.col_offset,
                                    f"allowed values: {', '.join(lt.values)}"
                                    if lt.kind == "enum" else "")
            evs = [f for _, f in items]
            negate = isinstance(node.ops[0], ast.NotIn)

            def member(env: Env) -> object:
                x = left(env)
                found = _any([np.equal(x, f(env)) for f in evs])
                return np.logical_not(found) if negate else found
            return BOOL, member
        return super().visit_Compare(node)


MAX_BINDINGS = 1_000_000  # quantifier bindings one invariant may enumerate on a topology


def _max_degree(env: Env) -> int:
    neighbours = env["__r__"].net.neighbours  # type: ignore[attr-defined]
    return max((len(v) for v in neighbours.values()), default=0)


def _count_bindings(env: Env, sizes: list[int], gen: ast.GeneratorExp) -> None:
    """Refuse a quantifier whose names range over more than MAX_BINDINGS combinations, before
    enumerating them."""
    bound = math.prod(sizes)
    if bound > MAX_BINDINGS:
        names = ", ".join(c.target.id for c in gen.generators  # type: ignore[attr-defined]
                          if isinstance(c.target, ast.Name))
        raise ExprError(f"the quantifier over {names} has up to {_magnitude(bound)} bindings "
                        f"(N = {env.get('N')}), at most {MAX_BINDINGS:,} can be evaluated",
                        gen.col_offset, _FEWER)


def _spend_bindings(env: Env, count: int) -> None:
    """Count the bindings an invariant's quantifiers enumerated: nested quantifiers multiply,
    so the whole invariant stops at MAX_BINDINGS too."""
    budget = env.get("__b__")
    if not isinstance(budget, list):
        return
    budget[0] += count
    if budget[0] > MAX_BINDINGS:
        raise ExprError(f"the invariant's quantifiers have more than {MAX_BINDINGS:,} "
                        f"bindings in all (N = {env.get('N')}), at most {MAX_BINDINGS:,} can "
                        "be evaluated", hint=_FEWER)


_FEWER = "quantify over fewer names, or over neighbours(i), or check fewer vehicles"


def _all(values: list) -> object:
    return functools.reduce(np.logical_and, values, np.True_)


def _any(values: list) -> object:
    return functools.reduce(np.logical_or, values, np.False_)


def _is_machine_call(node: ast.expr, ctx: Context) -> bool:
    return (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id in ctx.templates)


def check_text(text: str, ctx: Context) -> tuple[ast.expr, Evaluator]:
    """Parse and type-check an invariant; raises ExprError with a column offset."""
    src = str(text).strip()
    if not src:
        raise ExprError("empty invariant")
    tree = parse_bounded(src).body
    return tree, _InvChecker({"N": INT}, ctx, frozenset()).expect(tree, BOOL)


# ---- compilation for one network ------------------------------------------------------------
@dataclass(frozen=True)
class Conjunct:
    """One instance of (a part of) an invariant, with the slots it reads and its truth table."""

    invariant: InvariantDecl
    binding: tuple[tuple[str, int], ...]
    slots: tuple[int, ...]

    def describe(self) -> str:
        where = ", ".join(f"{k} = {v}" for k, v in self.binding)
        return f"invariant '{self.invariant.name}' is violated" + (f" ({where})" if where else "")


def _split(tree: ast.expr, checker: _InvChecker, env: dict, binding: tuple,
           out: list[tuple[ast.expr, _InvChecker, dict, tuple]]) -> None:
    """Top-level `and` and `all(...)` become separate conjuncts, one per binding."""
    if isinstance(tree, ast.BoolOp) and isinstance(tree.op, ast.And):
        for v in tree.values:
            _split(v, checker, env, binding, out)
        return
    if (isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id == "all"
            and len(tree.args) == 1 and isinstance(tree.args[0], ast.GeneratorExp)):
        gen = tree.args[0]
        body, domains = checker._generator(gen)
        names = [c.target.id for c in gen.generators]  # type: ignore[attr-defined]
        for e in domains(env):
            _split(gen.elt, body, e, binding + tuple((n, e[n]) for n in names), out)
        return
    out.append((tree, checker, env, binding))


class TooLarge(ExprError):
    """An invariant instance whose table would pass MAX_TABLE entries on this topology."""


@dataclass(frozen=True)
class Direct:
    """An instance too large to table, evaluated on one state at a time (`holds_in`):
    the simulator's monitor checks it at every protocol step, the search engines cannot."""

    conjunct: Conjunct
    evaluate: Evaluator
    env: dict
    divs: tuple[int, ...]

    def holds_in(self, net, state) -> bool:
        return bool(_truth(net, self.evaluate, {**self.env, "__b__": [0]}, {
            s: (int(state[s]) // d) * d
            for s, d in zip(self.conjunct.slots, self.divs, strict=True)}))


def _truth(net, evaluate: Evaluator, env: dict, values: Mapping[int, object]) -> np.ndarray:
    """An instance's truth where its slots hold `values` (numbers, or arrays: one axis per
    slot, for a whole table); a division by zero there counts as a violation."""
    zero: list = []
    value = np.asarray(evaluate({**env, "__r__": _Reader(net, values), "__z__": zero}))
    return value.astype(bool) & ~_any(zero)


def compile_invariants(net, errors: Collector, large: Collector | None = None,
                       direct: list[Direct] | None = None) -> tuple[list[Conjunct], np.ndarray]:
    """The conjuncts of the protocol's invariants on `net` and their int32 program for `holds`.
    Errors go to `errors`. With `large` and `direct`, an instance too large to table is said
    in `large` (once per invariant: the network reports it where tables are read) and kept in
    `direct` to be evaluated state by state; without them it is an error.

    Program: [n, then per conjunct: table offset, slot count, (slot, multiplier, divisor)*],
    then the tables (1 = holds); a slot's value is divided by its divisor (a machine's clock
    count) before it is multiplied. Topology-dependent errors (a machine that does not exist)
    go to `errors`.
    """
    p = net.protocol
    ctx = Context.of(p.templates, p.resources, p.channels, p.constants)
    conjuncts: list[Conjunct] = []
    tables: list[np.ndarray] = []
    headers: list[list[int]] = []
    for inv in p.invariants:
        tree, _ = check_text(inv.expr, ctx)
        parts: list[tuple[ast.expr, _InvChecker, dict, tuple]] = []
        base = {"N": net.n, "__r__": _Reader(net, {}), "__b__": [0]}
        try:
            _split(tree, _InvChecker({"N": INT}, ctx, frozenset()), base, (), parts)
            for node, checker, env, binding in parts:
                ev = checker.expect(node, BOOL)
                probe = _Reader(net, {})
                ev({**env, "__r__": probe, "__z__": []})
                slots = tuple(sorted(probe.reads))
                sizes = [_slot_size(net, s) for s in slots]
                divs = [_slot_div(net, s) for s in slots]
                combinations = math.prod(sizes)  # exact: numpy's product wraps round
                if combinations > MAX_TABLE:
                    split = "" if binding else "split it with all(... for i in vehicles) so " \
                        "each instance reads fewer machines, or "
                    big = TooLarge(f"one instance reads {len(slots)} state slots "
                                   f"({_magnitude(combinations)} combinations, at most "
                                   f"{MAX_TABLE:,} can be tabled)",
                                   hint=f"{split}check without the invariants "
                                        "(-p deadlock,livelock)")
                    if direct is None or large is None:
                        raise big
                    if not any(d.conjunct.invariant is inv for d in direct):  # said once
                        large.error(inv.loc, f"invariants.{inv.name}",
                                    f"on this topology: {big.message}", big.hint)
                    direct.append(Direct(Conjunct(inv, binding, slots), ev, env,
                                         tuple(divs)))
                    continue
                # Every combination at once: slot k's values along axis k (C order, as `holds`).
                grid = {s: np.arange(k, dtype=np.int64).reshape(
                            [k if a == b else 1 for b in range(len(slots))]) * d
                        for a, (s, k, d) in enumerate(zip(slots, sizes, divs, strict=True))}
                table = np.broadcast_to(_truth(net, ev, env, grid), sizes).ravel()
                mults = np.cumprod([1, *sizes[::-1]])[:-1][::-1] if sizes else []
                headers.append([len(slots)] + [int(v) for s, m, d in zip(slots, mults, divs,
                                                                         strict=True)
                                               for v in (s, m, d)])
                tables.append(table.astype(np.int32))
                conjuncts.append(Conjunct(inv, binding, slots))
        except ExprError as exc:  # TooLarge too, when no `direct` list takes it
            errors.error(inv.loc, f"invariants.{inv.name}", f"on this topology: {exc.message}",
                         exc.hint)
    head_len = 1 + sum(1 + len(h) for h in headers)
    prog: list[int] = [len(conjuncts)]
    offset = head_len
    for h, t in zip(headers, tables, strict=True):
        prog += [offset, *h]
        offset += len(t)
    return conjuncts, np.concatenate([np.asarray(prog, dtype=np.int32), *tables])


def _magnitude(n: int) -> str:
    """A count of any size, readably: 48,828,125, or about 10^348."""
    return f"{n:,}" if n < 10**12 else f"about 10^{len(str(n)) - 1}"


def _slot_div(net, slot: int) -> int:
    """Invariants do not read clocks: a machine's local state is seen as local // clocks
    (control × valuation), which keeps the tables of timed networks small."""
    return net.machine_info[slot].clocks if slot < len(net.machines) else 1


def _slot_size(net, slot: int) -> int:
    nm = len(net.machines)
    if slot < nm:
        return net.machine_info[slot].size // net.machine_info[slot].clocks
    if slot < nm + len(net.queues):
        chan = net.slot_channel[slot]
        return len(net.queue_contents[chan])
    return nm + 1


def conjunct_tables(net) -> list[tuple[tuple[int, ...], np.ndarray]]:
    """Each invariant instance of `net` as (slots read, truth table shaped by slot domains)."""
    prog, out, p = net.invariant_program, [], 1
    for c in net.conjuncts:
        off, ns = int(prog[p]), int(prog[p + 1])
        sizes = tuple(_slot_size(net, s) for s in c.slots)
        n = int(np.prod(sizes, dtype=np.int64)) if sizes else 1
        out.append((c.slots, np.asarray(prog[off:off + n]).reshape(sizes)))
        p += 2 + 3 * ns
    return out


def _holds(state, inv) -> int:
    """-1 when every conjunct holds in `state`, else the index of the first that fails."""
    p = 1
    for c in range(inv[0]):
        off, ns = inv[p], inv[p + 1]
        idx = 0
        for k in range(ns):
            q = p + 2 + 3 * k
            v, d = np.int64(state[inv[q]]), inv[q + 2]
            idx += (v if d == 1 else v // d) * inv[q + 1]  # d: a clock's projection
        if inv[off + idx] == 0:
            return c
        p += 2 + 3 * ns
    return -1


def __getattr__(name: str) -> object:
    """`holds` (compiled by numba) and NO_INVARIANTS (a numpy array) are made on first use, so
    that parsing a protocol (`fsmspec validate`) imports neither numba nor numpy."""
    if name == "holds":
        from verify.jit import njit
        value = njit(cache=True)(_holds)
    elif name == "NO_INVARIANTS":
        value = np.zeros(1, dtype=np.int32)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value

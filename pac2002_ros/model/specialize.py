"""Partial evaluation of the formula code for one tyre and one mode (plain-float backend).

The formulas are written once against a backend ``xp`` (STYLE §3.4).  For the node's few
wheels the plain-float backend is used, where Python's per-operation cost dominates.  This
module takes the *same source* of every formula function, substitutes the tyre's parameter
values (``P.PCX1`` → 1.6411) and the mode's switches (``M.limits`` → True), inlines the
backend (``xp.where(c, a, b)`` → ``a if c else b``, ``xp.sin`` → ``math.sin``), folds
constants (``x * 1.0`` → ``x``, ``x + 0.0`` → ``x``, ``0.0 * x`` → ``0.0``, constant branches)
and compiles the result.  No formula is written twice: the kernel is generated from the
formula modules and checked against them (``test/model/test_specialize.py``).

Semantics: identical to the plain-float backend for finite intermediate values; a folded
``0.0 * x`` is 0 where IEEE would give NaN for an infinite ``x`` (the model maps any
non-finite output to 0 anyway, see ``steady_state._sanitize``).
"""

from __future__ import annotations

import ast
import inspect
import math
import operator
import textwrap
from types import FunctionType

from pac2002_ros.model import backend, common, extras, fx, fy, mx_my, mz, turn_slip
from pac2002_ros.model.keys import SCALING_NAMES

_PARAM, _MODE, _XP = 'P', 'M', 'xp'
_CACHE_SIZE = 64
_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_CMPOPS = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
           ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne}
_MATH = ('sin', 'cos', 'tan', 'atan', 'exp', 'log10', 'sqrt', 'acos')
_PARAM_ONLY = ('q_a', 'q_fz1')   # functions of non-scaling parameters: evaluated at build
_KEEP = frozenset(SCALING_NAMES)   # scaling factors stay run-time look-ups (live ROS parameters)
WARMUP = 3    # calls with one parameter object before it is specialised


def _is_num(node: ast.AST) -> bool:
    return (isinstance(node, ast.Constant) and isinstance(node.value, (int, float))
            and not isinstance(node.value, bool))


def _const(value) -> ast.AST:
    if isinstance(value, float) and value < 0.0:          # keep the AST canonical
        return ast.UnaryOp(ast.USub(), ast.Constant(-value))
    return ast.Constant(value)


def _value(node: ast.AST):
    """Numeric value of a constant or a negated constant, else None."""
    if _is_num(node):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and _is_num(node.operand):
        return -node.operand.value
    return None


def _expr(text: str, **names: ast.AST) -> ast.AST:
    """Parse ``text`` and substitute the named placeholders by AST nodes."""
    tree = ast.parse(text, mode='eval').body

    class _Put(ast.NodeTransformer):
        def visit_Name(self, node):
            return names.get(node.id, node)

    return _Put().visit(tree)


def _inline(f: ast.AST, args: list) -> ast.AST | None:
    """Inline sgn, sgn⁺ and clamp of spec §0.2 when their argument is a plain name."""
    if not (isinstance(f, ast.Name) and args and isinstance(args[0], ast.Name)):
        return None
    x = args[0]
    if f.id == '_xp_sgn':
        return _expr('1.0 if X > 0.0 else (-1.0 if X < 0.0 else 0.0)', X=x)
    if f.id == '_xp_sgnp':
        return _expr('-1.0 if X < 0.0 else 1.0', X=x)
    if f.id == '_xp_clip' and all(_value(a) is not None for a in args[1:]):
        return _expr('LO if X < LO else (HI if X > HI else X)', X=x, LO=args[1], HI=args[2])
    return None


class _Specialiser(ast.NodeTransformer):
    """Substitute P, M and xp, inline the backend, fold constants (bottom-up)."""

    def __init__(self, P, M, names: dict[str, str]) -> None:
        self.P, self.M, self.names = P, M, names

    # --- substitution -------------------------------------------------------------------
    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and isinstance(node.ctx, ast.Load):
            base = node.value.id
            if base == _PARAM and node.attr not in _KEEP:
                v = getattr(self.P, node.attr)
                if isinstance(v, (int, float)) and math.isfinite(v):
                    return _const(float(v)) if not isinstance(v, bool) else ast.Constant(v)
            elif base == _MODE:
                return ast.Constant(getattr(self.M, node.attr))
            elif base == _XP and node.attr == 'pi':
                return ast.Constant(math.pi)
            elif base == _XP:
                return ast.Name(f'_xp_{node.attr}', ast.Load())
            elif f'{base}.{node.attr}' in self.names:
                return ast.Name(self.names[f'{base}.{node.attr}'], ast.Load())
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id in self.names:
            return ast.Name(self.names[node.id], ast.Load())
        return node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        func = node.func
        if isinstance(func, (ast.Name, ast.Attribute)):
            leaf = func.id if isinstance(func, ast.Name) else func.attr
            if leaf in _PARAM_ONLY and len(node.args) == 1 and isinstance(node.args[0], ast.Name):
                v = getattr(extras, leaf)(self.P)
                return ast.Constant(v if not isinstance(v, list) else tuple(v))
        self.generic_visit(node)
        f = node.func
        if isinstance(f, ast.Name) and f.id == '_xp_where' and len(node.args) == 3:
            c, a, b = node.args
            if isinstance(c, ast.Constant):
                return a if c.value else b
            return ast.IfExp(c, a, b)
        if isinstance(f, ast.Name) and f.id == '_xp_abs':
            f.id = 'abs'
        inlined = _inline(f, node.args)
        if inlined is not None:
            return inlined
        if isinstance(f, ast.Name) and f.id.startswith('_xp_') and f.id[4:] in _MATH:
            vals = [_value(a) for a in node.args]
            if vals and all(v is not None for v in vals):
                try:
                    return _const(float(getattr(backend.PY, f.id[4:])(*vals)))
                except (ValueError, OverflowError):
                    return node
        return node

    # --- folding ------------------------------------------------------------------------
    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.Not) and isinstance(node.operand, ast.Constant):
            return ast.Constant(not node.operand.value)
        if isinstance(node.op, ast.USub):
            v = _value(node.operand)
            if v is not None:
                return _const(-v) if v != 0.0 else ast.Constant(-v)
        return node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        a, b = _value(node.left), _value(node.right)
        op = type(node.op)
        if a is not None and b is not None and op in _BINOPS:
            try:
                r = _BINOPS[op](a, b)
            except (ZeroDivisionError, OverflowError):
                return node
            if isinstance(r, float) and math.isfinite(r):
                return _const(r)
            return node
        if op is ast.Mult:
            if a == 1.0:
                return node.right
            if b == 1.0:
                return node.left
            if a == 0.0 or b == 0.0:
                return ast.Constant(0.0)
        if op is ast.Add:
            if a == 0.0:
                return node.right
            if b == 0.0:
                return node.left
        if op is ast.Sub and b == 0.0:
            return node.left
        if op is ast.Div:
            if b == 1.0:
                return node.left
            if a == 0.0 and b is None:
                return ast.Constant(0.0)
        return node

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        self.generic_visit(node)
        if len(node.ops) == 1 and type(node.ops[0]) in _CMPOPS:
            a, b = _value(node.left), _value(node.comparators[0])
            if a is not None and b is not None:
                return ast.Constant(_CMPOPS[type(node.ops[0])](a, b))
        return node

    def visit_BoolOp(self, node: ast.BoolOp) -> ast.AST:
        self.generic_visit(node)
        is_and = isinstance(node.op, ast.And)
        rest = []
        for v in node.values:
            if isinstance(v, ast.Constant):
                if bool(v.value) != is_and:      # False in `and`, True in `or` decides
                    return ast.Constant(v.value)
                continue                          # neutral element: drop
            rest.append(v)
        if not rest:
            return ast.Constant(is_and)
        return rest[0] if len(rest) == 1 else ast.BoolOp(node.op, rest)

    def visit_IfExp(self, node: ast.IfExp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.test, ast.Constant):
            return node.body if node.test.value else node.orelse
        return node

    def visit_If(self, node: ast.If):
        self.generic_visit(node)
        if isinstance(node.test, ast.Constant):
            return (node.body if node.test.value else node.orelse) or [ast.Pass()]
        return node


def _locals(fn: ast.FunctionDef) -> set[str]:
    """Parameter and assigned names of ``fn``."""
    names = {a.arg for a in fn.args.args + fn.args.kwonlyargs}
    names.update(n.id for n in ast.walk(fn) if isinstance(n, ast.Name)
                 and isinstance(n.ctx, ast.Store))
    return names


def _propagate(fn: ast.FunctionDef) -> bool:
    """Replace names bound once to a constant by the constant; True if anything changed."""
    params = {a.arg for a in fn.args.args + fn.args.kwonlyargs}
    stores: dict[str, int] = dict.fromkeys(params, 2)
    for n in ast.walk(fn):
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
            stores[n.id] = stores.get(n.id, 0) + 1
    consts = {}
    for st in fn.body:
        if (isinstance(st, ast.Assign) and len(st.targets) == 1
                and isinstance(st.targets[0], ast.Name) and stores[st.targets[0].id] == 1
                and _value(st.value) is not None):
            consts[st.targets[0].id] = _value(st.value)
    if not consts:
        return False

    class _Sub(ast.NodeTransformer):
        def visit_Name(self, node):
            if isinstance(node.ctx, ast.Load) and node.id in consts:
                return _const(consts[node.id])
            return node

    _Sub().visit(fn)
    fn.body = [st for st in fn.body if not (isinstance(st, ast.Assign)
                                              and len(st.targets) == 1
                                              and isinstance(st.targets[0], ast.Name)
                                              and st.targets[0].id in consts)] or [ast.Pass()]
    return True


def _functions():
    """Return the formula functions (``xp`` as a parameter) by qualified name."""
    from pac2002_ros.model import steady_state

    mods = {'common': common, 'turn_slip': turn_slip, 'fx': fx, 'fy': fy, 'mz': mz,
            'mx_my': mx_my, 'extras': extras, 'steady_state': steady_state}
    out = {}
    for mname, mod in mods.items():
        for fname, obj in vars(mod).items():
            if (isinstance(obj, FunctionType) and obj.__module__ == mod.__name__
                    and fname not in _PARAM_ONLY and 'xp' in inspect.signature(obj).parameters):
                out[f'{mname}.{fname}'] = obj
    return mods, out


def _build(P, M):
    """Compile the specialised ``_solve`` for tyre ``P`` and mode ``M``."""
    mods, funcs = _functions()
    spec = {q: '_s_' + q.replace('.', '_') for q in funcs}
    namespace: dict = {}
    for mod in mods.values():
        namespace.update({k: v for k, v in vars(mod).items() if not k.startswith('__')})
    namespace.update({f'_xp_{k}': v for k, v in vars(backend.PY).items()})
    body = []
    for qual, fn in funcs.items():
        mname = qual.split('.')[0]
        names = {f'{m}.{f}': spec[f'{m}.{f}'] for m, f in (q.split('.') for q in funcs)}
        # unqualified calls inside module mname: its own functions and imported ones
        for q, obj in funcs.items():
            for alias, val in vars(mods[mname]).items():
                if val is obj:
                    names[alias] = spec[q]
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
        fdef = tree.body[0]
        for local in _locals(fdef):
            names.pop(local, None)
        fdef.name = spec[qual]
        fdef.decorator_list = []
        fdef.returns = None
        for a in fdef.args.args + fdef.args.kwonlyargs:
            a.annotation = None
        _Specialiser(P, M, names).visit(fdef)
        for _ in range(4):
            if not _propagate(fdef):
                break
            _Specialiser(P, M, {}).visit(fdef)
        body.append(fdef)
    module = ast.fix_missing_locations(ast.Module(body=body, type_ignores=[]))
    exec(compile(module, f'<pac2002 kernel {P.source or "params"}>', 'exec'), namespace)
    return namespace[spec['steady_state._solve']]


_BY_ID: dict[tuple[int, object], list] = {}        # (id(P), M) -> [P, kernel | None, calls]
_BY_STRUCTURE: dict[tuple, object] = {}             # (non-scaling values, M) -> kernel


def _structure(P) -> tuple:
    """Return the parameter values a kernel depends on (all but the scaling factors)."""
    return tuple(getattr(P, f) for f in P.__dataclass_fields__ if f not in _KEEP
                 and f not in ('source', 'warnings', 'defaults_used', 'extra'))


def kernel(P, M):
    """Specialised plain-float ``_solve`` for tyre ``P`` and mode ``M``, or None.

    None until ``P`` has been used ``WARMUP`` times (one-off evaluations, e.g. inside a fit,
    never pay the ~50 ms compilation).  Kernels are shared by parameter sets that differ only
    in their scaling factors, so a live change of ``scaling.*`` or ``W.mu`` compiles nothing.
    """
    key = (id(P), M)
    entry = _BY_ID.get(key)
    if entry is None or entry[0] is not P:
        if len(_BY_ID) >= 4 * _CACHE_SIZE:
            _BY_ID.pop(next(iter(_BY_ID)))
        _BY_ID[key] = [P, None, 1]
        return None
    if entry[1] is not None:
        return entry[1]
    entry[2] += 1
    if entry[2] < WARMUP:
        return None
    skey = (_structure(P), M)
    fn = _BY_STRUCTURE.get(skey)
    if fn is None:
        fn = _build(P, M)
        if len(_BY_STRUCTURE) >= _CACHE_SIZE:
            _BY_STRUCTURE.pop(next(iter(_BY_STRUCTURE)))
        _BY_STRUCTURE[skey] = fn
    entry[1] = fn
    return fn

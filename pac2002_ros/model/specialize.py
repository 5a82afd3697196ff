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
import linecache
import math
import operator
import textwrap
from types import FunctionType

from pac2002_ros.model import backend, common, extras, fx, fy, kinematics, mx_my, mz, turn_slip
from pac2002_ros.model.keys import SCALING_NAMES

_PARAM, _MODE, _XP = 'P', 'M', 'xp'
_CACHE_SIZE = 64
_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_CMPOPS = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
           ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne}
_MATH = ('sin', 'cos', 'tan', 'atan', 'exp', 'log10', 'sqrt', 'acos', 'cos_atan')
_PARAM_ONLY = ('q_a', 'q_fz1')   # functions of non-scaling parameters: evaluated at build
_KEEP = frozenset(SCALING_NAMES)   # scaling factors stay run-time look-ups (live ROS parameters)
WARMUP = 3    # calls with one parameter object before it is specialised
FUSE = True   # inline the formula functions into one kernel body (records scalar-replaced)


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


_RAISING = {'_xp_sqrt': 'sqrt', '_xp_exp': 'exp', '_xp_acos': 'acos'}


def _inline(f: ast.AST, args: list) -> ast.AST | None:
    """Inline the guarded backend helpers where plain Python gives the same result.

    sgn, sgn⁺ and clamp of spec §0.2 when their argument is a plain name; ``div`` by a
    non-zero constant; sqrt, exp and acos as the raw ``math`` functions, which raise instead
    of returning NaN/Inf only for absurd inputs — ``steady_state._row`` then evaluates that
    row on numpy (IEEE semantics).
    """
    if isinstance(f, ast.Name) and f.id in _RAISING:
        return ast.Call(ast.Attribute(ast.Name('math', ast.Load()), _RAISING[f.id], ast.Load()),
                        args, [])
    if isinstance(f, ast.Name) and f.id == '_xp_cos_atan' and len(args) == 1:
        square = 'X * X' if isinstance(args[0], ast.Name) else 'X ** 2'   # evaluate X once
        return _expr(f'1.0 / math.sqrt(1.0 + {square})', X=args[0])
    if (isinstance(f, ast.Name) and f.id == '_xp_div' and len(args) == 2
            and _value(args[1]) not in (None, 0.0)):
        return ast.BinOp(args[0], ast.Div(), args[1])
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
    """Substitute P, M and xp, inline the backend, fold constants (bottom-up).

    With a ``layout`` (the compiled target, :mod:`kernels`), a parameter ``P.X`` becomes the
    run-time element ``P[i]`` of a float array (``layout.index``) unless it is structural
    (``layout.fixed``: tested by a statement that returns, folded from ``P``); a
    parameter-only helper ``q_a(P)`` becomes its derived slots.
    """

    def __init__(self, P, M, names: dict[str, str], layout=None) -> None:
        self.P, self.M, self.names, self.layout = P, M, names, layout

    def _slot(self, i: int) -> ast.AST:
        return ast.Subscript(ast.Name(_PARAM, ast.Load()), ast.Constant(i), ast.Load())

    # --- substitution -------------------------------------------------------------------
    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and isinstance(node.ctx, ast.Load):
            base = node.value.id
            if base == _PARAM and self.layout is not None and node.attr not in self.layout.fixed:
                if node.attr not in self.layout.index:
                    raise SpecializeError(f'parameter P.{node.attr} is not in the kernel '
                                          'parameter layout (not a float field?)')
                return self._slot(self.layout.index[node.attr])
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
                if self.layout is not None:
                    slots = [self._slot(i) for i in self.layout.derived[leaf]]
                    return slots[0] if len(slots) == 1 else ast.Tuple(slots, ast.Load())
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
        if (len(node.ops) == 1 and isinstance(node.ops[0], (ast.Is, ast.IsNot))
                and isinstance(node.left, ast.Name) and node.left.id == _XP
                and ast.unparse(node.comparators[0]) in ('backend.PY', 'backend.NP')):
            same = ast.unparse(node.comparators[0]) == 'backend.PY'      # plain-float target
            return ast.Constant(same if isinstance(node.ops[0], ast.Is) else not same)
        if (len(node.ops) == 1 and isinstance(node.ops[0], (ast.Is, ast.IsNot))
                and isinstance(node.left, ast.Constant)
                and isinstance(node.comparators[0], ast.Constant)):
            same = node.left.value is node.comparators[0].value
            return ast.Constant(same if isinstance(node.ops[0], ast.Is) else not same)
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
    stores = _stores(fn)
    for a in fn.args.args + fn.args.kwonlyargs:     # a parameter is never a constant here
        stores[a.arg] = stores.get(a.arg, 0) + 2
    consts = {}
    for st in fn.body:
        if (isinstance(st, ast.Assign) and len(st.targets) == 1
                and isinstance(st.targets[0], ast.Name) and stores[st.targets[0].id] == 1):
            if _value(st.value) is not None:
                consts[st.targets[0].id] = _value(st.value)
            elif isinstance(st.value, ast.Constant) and isinstance(st.value.value, bool):
                consts[st.targets[0].id] = st.value.value              # a bound flag
    if not consts:
        return False

    class _Sub(ast.NodeTransformer):
        def visit_Name(self, node):
            if isinstance(node.ctx, ast.Load) and node.id in consts:
                v = consts[node.id]
                return ast.Constant(v) if isinstance(v, bool) else _const(v)
            return node

    _Sub().visit(fn)
    fn.body = [st for st in fn.body if not (isinstance(st, ast.Assign)
                                              and len(st.targets) == 1
                                              and isinstance(st.targets[0], ast.Name)
                                              and st.targets[0].id in consts)] or [ast.Pass()]
    return True


class SpecializeError(RuntimeError):
    """The formula source uses Python outside the generator's supported subset (a bug here)."""


# --- the supported subset -----------------------------------------------------------------
# The generator reads formula functions written against ``xp`` in a small subset of Python and
# emits code in a smaller one.  Anything else fails loudly (SpecializeError) at build time,
# never silently at run time.  Supported in formula source: assignments (single or tuple
# targets), if/else, ``for _ in range(n)`` with break, return, expressions of + - * / **,
# unary -/not, comparisons (< <= > >= == != is/is not None), and/or, & and | of comparisons,
# ``xp is backend.PY``, conditional expressions,
# calls of xp.*, math.*, abs, range, formula functions and records (NamedTuples), attribute
# reads P.X, M.x, xp.x, module.function and record.field.  Generated kernels additionally
# contain no records, no attribute reads except math.x (and P.X on the Python target).
_OK_NODES = (ast.Module, ast.FunctionDef, ast.arguments, ast.arg, ast.Assign, ast.If, ast.For,
             ast.Break, ast.Pass, ast.Return, ast.Expr, ast.Name, ast.Constant, ast.BinOp,
             ast.UnaryOp, ast.BoolOp, ast.Compare, ast.IfExp, ast.Call, ast.Attribute,
             ast.Subscript, ast.Tuple, ast.Load, ast.Store, ast.Add, ast.Sub, ast.Mult,
             ast.Div, ast.Pow, ast.USub, ast.UAdd, ast.Not, ast.And, ast.Or, ast.Lt, ast.LtE,
             ast.Gt, ast.GtE, ast.Eq, ast.NotEq, ast.BitAnd, ast.BitOr, ast.Is, ast.IsNot)
_OUT_NODES = tuple(n for n in _OK_NODES if n not in (ast.Is, ast.IsNot, ast.Module))


def check_subset(tree: ast.AST, where: str, *, generated: bool = False,
                 allowed_calls: frozenset[str] = frozenset(),
                 allowed_names: frozenset[str] = frozenset()) -> None:
    """Raise SpecializeError on any construct outside the supported subset.

    ``generated``: check an emitted kernel (stricter: no ``is``, no None, only ``math.x``
    attributes, calls only of ``allowed_calls`` and ``math.*``, free names only
    ``allowed_names``).
    """
    ok = _OUT_NODES if generated else _OK_NODES
    local = _locals(tree) if isinstance(tree, ast.FunctionDef) else set()
    for n in ast.walk(tree):
        bad = None
        if not isinstance(n, ok):
            bad = type(n).__name__
        elif isinstance(n, ast.FunctionDef) and (n.args.vararg or n.args.kwarg
                                                 or n.args.posonlyargs):
            bad = '*args/**kwargs'
        elif isinstance(n, ast.For) and not (
                isinstance(n.iter, ast.Call) and isinstance(n.iter.func, ast.Name)
                and n.iter.func.id == 'range' and isinstance(n.target, ast.Name) and not n.orelse):
            bad = 'a for loop other than `for name in range(...)`'
        elif isinstance(n, ast.Call) and n.keywords:
            bad = 'keyword arguments'
        elif isinstance(n, ast.Expr) and not (isinstance(n.value, ast.Constant)
                                              and isinstance(n.value.value, str)):
            bad = 'an expression statement'
        elif generated:
            if isinstance(n, ast.Constant) and not isinstance(n.value, (int, float, str)):
                bad = f'constant {n.value!r}'
            elif isinstance(n, ast.Attribute) and not (
                    isinstance(n.value, ast.Name) and n.value.id in ('math', _PARAM)):
                bad = f'attribute {ast.unparse(n)}'
            elif isinstance(n, ast.Call):
                f = n.func
                name = (f.id if isinstance(f, ast.Name) else
                        f'math.{f.attr}' if isinstance(f, ast.Attribute)
                        and isinstance(f.value, ast.Name) and f.value.id == 'math' else None)
                if name is None or not (name in allowed_calls or name.startswith('math.')):
                    bad = f'call of {ast.unparse(f)}'
            elif (isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)
                  and n.id not in local and n.id not in allowed_names):
                bad = f'free name {n.id!r}'
            elif isinstance(n, ast.Subscript) and not (
                    isinstance(n.value, ast.Name) and n.value.id == _PARAM
                    and isinstance(n.slice, ast.Constant) and isinstance(n.slice.value, int)):
                bad = f'subscript {ast.unparse(n)}'
        if bad:
            line = getattr(n, 'lineno', '?')
            raise SpecializeError(f'{where}, line {line}: unsupported construct: {bad}')


def _functions():
    """Return the formula modules and their formula functions.

    A formula function takes the backend ``xp``, or (outside the orchestration module
    ``steady_state``) the parameters ``P`` first, e.g. ``extras.carcass_stiffness(P, ...)``.
    """
    from pac2002_ros.model import steady_state

    mods = {'common': common, 'turn_slip': turn_slip, 'fx': fx, 'fy': fy, 'mz': mz,
            'mx_my': mx_my, 'extras': extras, 'kinematics': kinematics,
            'steady_state': steady_state}
    out = {}
    for mname, mod in mods.items():
        for fname, obj in vars(mod).items():
            if (isinstance(obj, FunctionType) and obj.__module__ == mod.__name__
                    and fname not in _PARAM_ONLY
                    and ('xp' in (sig := list(inspect.signature(obj).parameters))
                         or (sig[:1] == [_PARAM] and mname != 'steady_state'))):
                out[f'{mname}.{fname}'] = obj
    return mods, out


def _reads_scaling(fn: FunctionType) -> list[str]:
    """Scaling factors (live ROS parameters) a function reads as ``P.X``."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    return sorted({n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
                   and isinstance(n.value, ast.Name) and n.value.id == _PARAM
                   and n.attr in _KEEP})


def _check_param_only() -> None:
    """Refuse a helper folded at build time (``_PARAM_ONLY``) that reads a live scaling factor."""
    for name in _PARAM_ONLY:
        read = _reads_scaling(getattr(extras, name))
        if read:
            raise SpecializeError(f'extras.{name} is evaluated when a kernel is built but reads '
                                  f'the live scaling factor(s) {", ".join(read)}; remove it '
                                  'from _PARAM_ONLY or stop reading them')


def _namespace(mods) -> tuple[dict, frozenset[str]]:
    """Return the merged globals of the formula modules and the names defined twice differently.

    The generated code runs in one namespace; a name bound to different objects in two
    modules (``TINY = 1e-12`` here, ``TINY = 1e-9`` there) would silently take one value, so
    such names are returned as ambiguous and a kernel that reads one is refused.
    """
    namespace: dict = {}
    ambiguous: set[str] = set()
    for mod in mods.values():
        for k, v in vars(mod).items():
            if k.startswith('__'):
                continue
            if k in namespace and namespace[k] is not v and not (
                    isinstance(v, float) and namespace[k] == v):
                ambiguous.add(k)
            namespace[k] = v
    return namespace, frozenset(ambiguous)


class _Bind(ast.NodeTransformer):
    """Bind arguments of the root to constants (``None``, ``False``) or mark them given."""

    def __init__(self, consts: dict, given: frozenset[str]) -> None:
        self.consts, self.given = consts, given

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        self.generic_visit(node)
        if (len(node.ops) == 1 and isinstance(node.ops[0], (ast.Is, ast.IsNot))
                and isinstance(node.left, ast.Name) and node.left.id in self.given
                and isinstance(node.comparators[0], ast.Constant)
                and node.comparators[0].value is None):
            return ast.Constant(isinstance(node.ops[0], ast.IsNot))
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if isinstance(node.ctx, ast.Load) and node.id in self.consts:
            return ast.Constant(self.consts[node.id])
        return node


def _fold_none(body: list, given: frozenset[str] = frozenset()) -> list:
    """Fold ``x is None`` / ``x is not None`` where ``x`` is known at top level.

    A name last bound at top level to ``None`` is None; to any other expression (after
    binding, a kernel has no other source of None), not None.  Names stored in nested blocks
    are unknown after the block.  Only tests evaluated before any nested store are folded.
    ``given``: arguments known not to be None.
    """
    known: dict[str, bool] = dict.fromkeys(given, False)

    def fold(expr: ast.AST) -> ast.AST:
        class _F(ast.NodeTransformer):
            def visit_Compare(self, node):
                self.generic_visit(node)
                if (len(node.ops) == 1 and isinstance(node.ops[0], (ast.Is, ast.IsNot))
                        and isinstance(node.left, ast.Name) and node.left.id in known
                        and isinstance(node.comparators[0], ast.Constant)
                        and node.comparators[0].value is None):
                    is_none = known[node.left.id]
                    return ast.Constant(is_none if isinstance(node.ops[0], ast.Is)
                                        else not is_none)
                return node
        return _F().visit(expr)

    for st in body:
        if isinstance(st, ast.Assign):
            st.value = fold(st.value)
            if len(st.targets) == 1 and isinstance(st.targets[0], ast.Name):
                v = st.value
                name = st.targets[0].id
                if isinstance(v, ast.Constant):
                    known[name] = v.value is None
                elif isinstance(v, ast.Name):
                    if v.id in known:
                        known[name] = known[v.id]
                    else:
                        known.pop(name, None)
                else:
                    known[name] = False
                continue
        elif isinstance(st, ast.If):
            st.test = fold(st.test)
        for n in ast.walk(st):
            if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                known.pop(n.id, None)
    return body


def _generate(P, M, pick: tuple[int, ...] | None, root: str, layout=None,
              bind: dict | None = None):
    """Specialised, fused AST of formula function ``root`` and the namespace it runs in.

    ``layout``: parameters as a run-time array (compiled target, see ``_Specialiser``).
    ``bind``: root arguments bound to constants (``{'phi': None, 'vector': False}``) or, with
    the value ``GIVEN``, known not to be None.
    Returns ``(module, namespace, ambiguous, root_name)``.
    """
    _check_param_only()
    mods, funcs = _functions()
    spec = {q: '_s_' + q.replace('.', '_') for q in funcs}
    namespace, ambiguous = _namespace(mods)
    namespace.update({f'_xp_{k}': v for k, v in vars(backend.PY).items()})
    namespace['math'] = math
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
        check_subset(fdef, f'{inspect.getsourcefile(fn)}: {qual}')
        for local in _locals(fdef):
            names.pop(local, None)
        fdef.name = spec[qual]
        fdef.decorator_list = []
        fdef.returns = None
        for a in fdef.args.args + fdef.args.kwonlyargs:
            a.annotation = None
        if qual == root and bind:
            consts = {k: v for k, v in bind.items() if v is not GIVEN}
            _Bind(consts, frozenset(k for k, v in bind.items() if v is GIVEN)).visit(fdef)
        _Specialiser(P, M, names, layout).visit(fdef)
        for _ in range(4):
            if not _propagate(fdef):
                break
            _Specialiser(P, M, {}, layout).visit(fdef)
        body.append(fdef)
    if root not in spec:
        raise SpecializeError(f'unknown root {root!r}')
    if FUSE or layout is not None:   # the callees stay defined for calls left in expressions
        given = frozenset(k for k, v in (bind or {}).items() if v is GIVEN)
        fused = _fuse({f.name: f for f in body}, spec[root], P, M, namespace, pick, layout,
                      given)
        body = [f for f in body if f.name != spec[root]] + [fused]
    module = ast.fix_missing_locations(ast.Module(body=body, type_ignores=[]))
    return module, namespace, ambiguous, spec[root]


GIVEN = object()   # marks a bound root argument as "not None" (see ``_generate``)
_KERNEL_SOURCES: dict[str, str] = {}   # filename -> generated source (for linecache)


def _register_source(filename: str, source: str) -> None:
    """Make ``source`` visible to tracebacks, pdb and profilers under ``filename``."""
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    _KERNEL_SOURCES[filename] = source


def _build(P, M, pick: tuple[int, ...] | None = None, root: str = 'steady_state._solve'):
    """Compile the specialised formula function ``root`` for tyre ``P`` and mode ``M``.

    ``root`` is a qualified name of a formula function (``steady_state._solve`` by default,
    or e.g. ``common.rolling_radius``, ``kinematics.wheel_slips``).  With ``pick`` (output
    indices), the kernel returns only those outputs, in that order, and the computations
    nothing picked needs are removed (dead assignments).  The generated source is
    registered with ``linecache`` (tracebacks show its lines).
    """
    module, namespace, ambiguous, name = _generate(P, M, pick, root)
    for fdef in module.body:
        free = {n.id for n in ast.walk(fdef) if isinstance(n, ast.Name)
                and isinstance(n.ctx, ast.Load)} - _locals(fdef)
        clash = sorted(free & ambiguous)
        if clash:
            raise SpecializeError(f'{fdef.name} reads {", ".join(clash)}, defined differently '
                                  'in two formula modules (merged namespace)')
        check_subset(fdef, f'kernel {fdef.name}')
    source = ast.unparse(module) + '\n'
    filename = f'<pac2002 kernel {root} {P.source or "params"} #{len(_KERNEL_SOURCES)}>'
    _register_source(filename, source)
    exec(compile(source, filename, 'exec'), namespace)
    return namespace[name]


# --- fusion: inline the formula functions into one body, then scalar-replace records --------

class _Rename(ast.NodeTransformer):
    def __init__(self, mapping: dict[str, str]) -> None:
        self.mapping = mapping

    def visit_Name(self, node: ast.Name) -> ast.AST:
        new = self.mapping.get(node.id)
        return ast.Name(new, node.ctx) if new else node


def _single_return(fdef: ast.FunctionDef) -> bool:
    """Return whether the only ``return`` of ``fdef`` is its last top-level statement."""
    returns = [n for n in ast.walk(fdef) if isinstance(n, ast.Return)]
    return len(returns) == 1 and fdef.body[-1] is returns[0]


def _truncate_after_return(body: list) -> list:
    """Drop the dead statements after a top-level return (left by folded branches)."""
    for i, st in enumerate(body):
        if isinstance(st, ast.Return):
            return body[:i + 1]
    return body


class _Inliner:
    """Inline calls ``target = f(args)`` of the specialised functions into a body."""

    def __init__(self, fdefs: dict[str, ast.FunctionDef]) -> None:
        self.fdefs = fdefs
        self.count = 0

    def _callee(self, value: ast.AST) -> ast.FunctionDef | None:
        if (isinstance(value, ast.Call) and isinstance(value.func, ast.Name)
                and value.func.id in self.fdefs and not value.keywords
                and not any(isinstance(a, ast.Starred) for a in value.args)):
            fdef = self.fdefs[value.func.id]
            return fdef if _single_return(fdef) else None
        return None

    def _expand(self, fdef: ast.FunctionDef, call: ast.Call, target: ast.AST | None) -> list:
        self.count += 1
        tag = f'_i{self.count}_'
        mapping = {name: tag + name for name in _locals(fdef)}
        params = [a.arg for a in fdef.args.args]
        defaults = dict(zip(params[len(params) - len(fdef.args.defaults):], fdef.args.defaults,
                            strict=True))
        out = []
        for i, name in enumerate(params):
            value = call.args[i] if i < len(call.args) else defaults[name]
            out.append(ast.Assign([ast.Name(mapping[name], ast.Store())], value))
        body = [_Rename(mapping).visit(ast.parse(ast.unparse(st)).body[0])
                for st in fdef.body[:-1]
                if not (isinstance(st, ast.Expr) and isinstance(st.value, ast.Constant))]
        ret = _Rename(mapping).visit(ast.parse(ast.unparse(fdef.body[-1])).body[0]).value
        out += self.block(body)
        if target is not None:
            if (isinstance(target, ast.Tuple) and isinstance(ret, ast.Tuple)
                    and len(target.elts) == len(ret.elts)):
                out += [ast.Assign([t], v) for t, v in zip(target.elts, ret.elts, strict=True)]
            else:
                out.append(ast.Assign([target], ret))
        return out

    def _hoist(self, st: ast.Assign) -> list:
        """``t = g(f(x))`` -> ``_call_k = f(x); t = g(_call_k)`` for unconditional calls ``f``.

        Calls of the specialised functions inside an expression are bound to fresh names
        first, so the statement-level inliner reaches them; calls inside a conditional
        (``a if c else f(x)``, ``c and f(x)``) stay where they are (evaluated only there).
        """
        pre: list = []
        inliner = self

        class _H(ast.NodeTransformer):
            def visit_IfExp(self, node):
                node.test = self.visit(node.test)
                return node

            def visit_BoolOp(self, node):
                node.values[0] = self.visit(node.values[0])
                return node

            def visit_Call(self, node):
                self.generic_visit(node)
                if inliner._callee(node) is None:
                    return node
                inliner.count += 1
                name = f'_call_{inliner.count}'
                pre.append(ast.Assign([ast.Name(name, ast.Store())], node))
                return ast.Name(name, ast.Load())

        if self._callee(st.value) is None:
            st.value = _H().visit(st.value)
        return pre

    def block(self, body: list) -> list:
        """Inline every eligible call site of a statement list (recursively)."""
        out = []
        for st in body:
            if isinstance(st, ast.Return) and st.value is not None:
                fdef = self._callee(st.value)
                if fdef is not None:                 # return f(x) -> _ret = f(x); return _ret
                    self.count += 1
                    name = f'_ret_{self.count}'
                    out += self._expand(fdef, st.value, ast.Name(name, ast.Store()))
                    out.append(ast.Return(ast.Name(name, ast.Load())))
                    continue
            if isinstance(st, ast.Assign) and len(st.targets) == 1:
                for h in self._hoist(st):
                    out += self._expand(self._callee(h.value), h.value, h.targets[0])
                fdef = self._callee(st.value)
                if fdef is not None:
                    out += self._expand(fdef, st.value, st.targets[0])
                    continue
            for field in ('body', 'orelse'):
                if isinstance(st, (ast.If, ast.For, ast.While)) and getattr(st, field):
                    setattr(st, field, self.block(getattr(st, field)) or [ast.Pass()])
            out.append(st)
        return out


def _nested_stores(body: list) -> set[str]:
    """Names stored inside nested blocks (if/for/while) of a statement list."""
    out: set[str] = set()
    for st in body:
        if isinstance(st, (ast.If, ast.For, ast.While)):
            for n in ast.walk(st):
                if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
                    out.add(n.id)
    return out


def _split_tuples(body: list) -> list:
    """Split ``a, b = (x, y)`` into ``a = x; b = y`` when no target is read on the right."""
    out = []
    for st in body:
        if (isinstance(st, ast.Assign) and len(st.targets) == 1
                and isinstance(st.targets[0], ast.Tuple) and isinstance(st.value, ast.Tuple)
                and len(st.targets[0].elts) == len(st.value.elts)
                and all(isinstance(t, ast.Name) for t in st.targets[0].elts)):
            targets = {t.id for t in st.targets[0].elts}
            reads = {n.id for n in ast.walk(st.value) if isinstance(n, ast.Name)}
            if not targets & reads:
                out += [ast.Assign([t], v) for t, v in zip(st.targets[0].elts, st.value.elts,
                                                           strict=True)]
                continue
        for field in ('body', 'orelse'):
            if isinstance(st, (ast.If, ast.For, ast.While)) and getattr(st, field):
                setattr(st, field, _split_tuples(getattr(st, field)))
        out.append(st)
    return out


def _ssa(fn: ast.FunctionDef) -> None:
    """Give every top-level re-assignment of a name a new version (straight-line SSA)."""
    skip = _nested_stores(fn.body)
    current: dict[str, str] = {}
    seen: dict[str, int] = {a.arg: 1 for a in fn.args.args + fn.args.kwonlyargs}
    for st in fn.body:
        if isinstance(st, ast.Assign):
            st.value = _Rename(current).visit(st.value)
        else:
            _Rename(current).visit(st)
        if isinstance(st, ast.Assign):
            for t in st.targets:
                for n in ast.walk(t):
                    if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store) \
                            and n.id not in skip:
                        k = seen.get(n.id, 0)
                        seen[n.id] = k + 1
                        if k:
                            new = f'{n.id}__v{k}'
                            current[n.id] = new
                            n.id = new
                        else:
                            current.pop(n.id, None)


def _hoist_record_args(body: list, records: dict[str, tuple[str, ...]]) -> list:
    """Bind the non-trivial arguments of top-level ``r = Record(...)`` to fresh names.

    ``_hoisted_i = expr; r = Record(_hoisted_i, ...)`` evaluates the same expressions in the
    same order; with every argument a constant or a name bound once, ``_simplify`` can then
    replace ``r.field`` by the argument and drop the record.
    """
    out, k = [], 0
    for st in body:
        v = st.value if isinstance(st, ast.Assign) else None
        if (isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and v.func.id in records
                and not v.keywords):
            args = []
            for a in v.args:
                if isinstance(a, ast.Constant):
                    args.append(a)
                    continue
                k += 1
                name = f'_hoisted_{k}'
                out.append(ast.Assign([ast.Name(name, ast.Store())], a))
                args.append(ast.Name(name, ast.Load()))
            v.args = args
        out.append(st)
    return out


def _loads(fn: ast.AST) -> dict[str, int]:
    counts: dict[str, int] = {}
    for n in ast.walk(fn):
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load):
            counts[n.id] = counts.get(n.id, 0) + 1
    return counts


def _stores(fn: ast.AST) -> dict[str, int]:
    counts: dict[str, int] = {}
    for n in ast.walk(fn):
        if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store):
            counts[n.id] = counts.get(n.id, 0) + 1
    return counts


def _simplify(fn: ast.FunctionDef, records: dict[str, tuple[str, ...]], namespace: dict) -> bool:
    """Alias propagation, scalar replacement of records, dead assignments; True if changed."""
    stores = _stores(fn)
    for a in fn.args.args + fn.args.kwonlyargs:   # an argument bound nowhere else: once
        stores[a.arg] = stores.get(a.arg, 0) * 2 + 1
    fields: dict[str, dict[str, ast.AST]] = {}
    alias: dict[str, ast.AST] = {}
    for st in ast.walk(fn):
        if not (isinstance(st, ast.Assign) and len(st.targets) == 1
                and isinstance(st.targets[0], ast.Name) and stores[st.targets[0].id] == 1):
            continue
        name, v = st.targets[0].id, st.value
        if isinstance(v, ast.Name) and stores.get(v.id, 1) == 1 and v.id != name:
            alias[name] = v                                      # a = b, both bound once
        elif (isinstance(v, ast.Call) and isinstance(v.func, ast.Name)
              and v.func.id in records and not v.keywords
              and len(v.args) == len(records[v.func.id])
              and all(isinstance(x, ast.Constant) or _value(x) is not None
                      or (isinstance(x, ast.Name) and stores.get(x.id, 0) == 1)
                      for x in v.args)):
            fields[name] = dict(zip(records[v.func.id], v.args, strict=True))
        elif isinstance(v, (ast.Name, ast.Attribute)):           # a module-level record
            obj = namespace.get(v.id) if isinstance(v, ast.Name) else None
            if (isinstance(v, ast.Attribute) and isinstance(v.value, ast.Name)
                    and v.value.id in namespace):
                obj = getattr(namespace[v.value.id], v.attr, None)
            if isinstance(obj, tuple) and hasattr(obj, '_fields') and all(
                    isinstance(x, (int, float)) for x in obj):
                fields[name] = {f: _const(float(x)) for f, x in zip(obj._fields, obj,
                                                                   strict=True)}

    changed = False

    class _Sub(ast.NodeTransformer):
        def visit_Name(self, node):
            nonlocal changed
            if isinstance(node.ctx, ast.Load) and node.id in alias:
                changed = True
                return ast.Name(alias[node.id].id, ast.Load())
            return node

        def visit_Attribute(self, node):
            self.generic_visit(node)
            nonlocal changed
            if (isinstance(node.value, ast.Name) and isinstance(node.ctx, ast.Load)
                    and node.value.id in fields and node.attr in fields[node.value.id]):
                changed = True
                return ast.parse(ast.unparse(fields[node.value.id][node.attr]),
                                 mode='eval').body
            return node

    _Sub().visit(fn)
    loads = _loads(fn)

    class _Dead(ast.NodeTransformer):
        def visit_Assign(self, node):
            nonlocal changed
            names = [n.id for t in node.targets
                     for n in (t.elts if isinstance(t, ast.Tuple) else [t])
                     if isinstance(n, ast.Name)]
            whole = sum(len(t.elts) if isinstance(t, ast.Tuple) else 1 for t in node.targets)
            if len(names) == whole and not any(loads.get(n) for n in names):
                changed = True
                return None
            return node

    _Dead().visit(fn)
    for n in ast.walk(fn):               # a block emptied by _Dead still needs a statement
        if isinstance(n, (ast.If, ast.For, ast.While, ast.FunctionDef)) and not n.body:
            n.body = [ast.Pass()]
    return changed


def _fuse(fdefs: dict[str, ast.FunctionDef], root: str, P, M, namespace: dict,
          pick: tuple[int, ...] | None = None, layout=None, given: frozenset[str] = frozenset()):
    """Inline everything reachable from ``root`` and simplify the single function left."""
    records = {name: obj._fields for name, obj in namespace.items()
               if isinstance(obj, type) and issubclass(obj, tuple) and hasattr(obj, '_fields')}
    for fdef in fdefs.values():
        fdef.body = _truncate_after_return(fdef.body)
    fn = fdefs[root]
    inliner = _Inliner({k: v for k, v in fdefs.items() if k != root})
    for _ in range(8):                      # nested calls appear as callees are expanded
        before = inliner.count
        fn.body = inliner.block(fn.body)
        if inliner.count == before:
            break
    ret = fn.body[-1]
    if ((pick is not None or layout is not None)
            and isinstance(ret, ast.Return) and isinstance(ret.value, ast.Call)
            and isinstance(ret.value.func, ast.Name) and ret.value.func.id in records
            and not ret.value.keywords):
        ret.value = ast.Tuple(ret.value.args, ast.Load())   # a record result: its fields
    if pick is not None:
        if not (isinstance(ret, ast.Return) and isinstance(ret.value, ast.Tuple)):
            raise RuntimeError('pick needs a root ending in `return (...)`')
        ret.value.elts = [ret.value.elts[i] for i in pick]
    fn.body = _split_tuples(fn.body)
    for _ in range(3):                      # known None / not None (bound arguments)
        fn.body = _fold_none(fn.body, given)
        _Specialiser(P, M, {}, layout).visit(fn)
        fn.body = _truncate_after_return(fn.body)
    _ssa(fn)
    fn.body = _hoist_record_args(fn.body, records)
    for _ in range(12):
        fn.body = _split_tuples(fn.body)
        changed = _propagate(fn)
        _Specialiser(P, M, {}, layout).visit(fn)
        changed = _simplify(fn, records, namespace) or changed
        if not changed:
            break
    return fn


_BY_ID: dict[tuple, list] = {}   # (id(P), id(M), pick, root) -> [P, kernel | None, calls, M]
_BY_STRUCTURE: dict[tuple, object] = {}   # (non-scaling values, M, pick, root) -> kernel


_GETTERS: dict[type, operator.attrgetter] = {}


def _structure(P) -> tuple:
    """Return the parameter values a kernel depends on (all but the scaling factors)."""
    get = _GETTERS.get(type(P))
    if get is None:
        get = _GETTERS[type(P)] = operator.attrgetter(*(
            f for f in P.__dataclass_fields__ if f not in _KEEP
            and f not in ('source', 'warnings', 'defaults_used', 'extra')))
    return get(P)      # one C call (the node builds candidate models on every W.mu change)


def kernel(P, M, pick: tuple[int, ...] | None = None, root: str = 'steady_state._solve'):
    """Specialised plain-float formula function ``root`` for tyre ``P``, mode ``M``, or None.

    None until ``P`` has been used ``WARMUP`` times (one-off evaluations, e.g. inside a fit,
    never pay the ~50 ms compilation).  Kernels are shared by parameter sets that differ only
    in their scaling factors, so a live change of ``scaling.*`` or ``W.mu`` compiles nothing.
    With ``pick``, the kernel returns only those outputs; ``root`` selects the formula
    function (see ``_build``).
    """
    key = (id(P), id(M), pick, root)
    entry = _BY_ID.get(key)
    if entry is None or entry[0] is not P or entry[3] is not M:
        if len(_BY_ID) >= 4 * _CACHE_SIZE:
            _BY_ID.pop(next(iter(_BY_ID)))
        _BY_ID[key] = [P, None, 1, M]
        return None
    if entry[1] is not None:
        return entry[1]
    entry[2] += 1
    if entry[2] < WARMUP:
        return None
    skey = (_structure(P), M, pick, root)
    fn = _BY_STRUCTURE.get(skey)
    if fn is None:
        fn = _build(P, M, pick, root)
        if len(_BY_STRUCTURE) >= _CACHE_SIZE:
            _BY_STRUCTURE.pop(next(iter(_BY_STRUCTURE)))
        _BY_STRUCTURE[skey] = fn
    entry[1] = fn
    return fn

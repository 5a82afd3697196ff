"""The compiled step of the transient models: all wheels in one numba call (issue 9).

Generated, like the steady-state kernels (``kernels.py``), from the one source of every
equation: the per-wheel step ``base.wheel_step`` with the model's ``update`` and everything
they call in ``model/transient/`` (the *step functions*, written on floats and NamedTuples)
is copied into a generated module, where

* the callables the Python path passes in (``update``, ``law``, ``law_old``, ``radius``,
  ``slips``: the *hooks*) become module functions: the model's update, the Magic Formula
  kernel of the mode (``_solve`` fused, parameters a run-time array), E19-E21, E2-E8;
* a formula function called as ``f(backend.PY, ...)`` (E9, E13, E119, P9, the spin bracket)
  becomes its generated kernel (``kernels.kernel_function``);
* ``M.x`` is the mode's constant (folded), module constants are inlined;
* a generated loop ``step(dt, U, S, PA, PO, C, out)`` steps every wheel: inputs U (6, N),
  states S (N, n_state) flattened from the model's state NamedTuple, packed parameters of
  the current and the previous law PA, PO (N, n_param), constants C (N, n_const), outputs
  (N, 13) in TireForces order.

A second loop ``loads(X, PA, VC, T, out)`` gives every wheel's vertical load from its
deflection: ``vertical.vertical_load`` and what it calls (module ``vertical`` is a step module
too), with ``VerticalConst`` rows VC and the padded tables T (:func:`vertical_arrays`).

A step function may use: assignments (tuple unpacking), if/else, conditional expressions,
arithmetic and comparisons, ``math.*``, ``abs``/``min``/``max``/``int``, ``for name in
range(...)`` with ``break``, subscripts of its array arguments (the vertical tables),
NamedTuple construction and field reads, calls of step functions, formula functions and
hooks.  Anything else raises ``SpecializeError`` when the module is generated.  One module
serves every tyre of a mode and structure (``kernels.structure``), any live scaling factor or
W.mu (data), and any wheel count; it is compiled once per machine and cached on disk (kernels.py).
"""

from __future__ import annotations

import ast
import builtins
from dataclasses import dataclass
import functools
import inspect
from pathlib import Path
import textwrap
from types import FunctionType, ModuleType
import typing

import numpy as np

from pac2002_ros.errors import ModelInputError
from pac2002_ros.model import kernels, specialize, vertical
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.steady_state import _FORCE_IDX, Forces
from pac2002_ros.model.transient import base

# modules of the step functions: the transient models and the vertical load (vertical.py)
_STEP_MODULES = ('pac2002_ros.model.transient', 'pac2002_ros.model.vertical')
HOOK_KERNELS = {'radius': 'common.rolling_radius', 'slips': 'kinematics.wheel_slips'}
LAW_HOOKS = ('law', 'law_old')
DROPPED = ('update', *LAW_HOOKS, *HOOK_KERNELS, 'M')   # step-function arguments bound here
_BUILTINS = ('abs', 'min', 'max', 'int', 'range')   # range: only as `for name in range(...)`
N_OUT = len(base.TireForces._fields)


@dataclass(frozen=True)
class StepSpec:
    """What one compiled step module is generated from: model, mode and structure."""

    model: str           # the model's name (transient.MODELS)
    mode: Mode
    structure: tuple     # kernels.structure of the wheels' parameters
    eager = ('step', 'loads')    # what kernels.load compiles (the module's EAGER)

    def source(self) -> str:
        """Return the generated module (kernels.load writes, imports and compiles it)."""
        return generate(self)

    def digest(self) -> str:
        """Hash of the step sources (part of the disk-cache key)."""
        return kernels.files_digest((*sorted(Path(__file__).parent.glob('*.py')),
                                     Path(vertical.__file__)))


def _model_class(name: str):
    from pac2002_ros.model.transient import MODELS

    return MODELS[name]


# --- NamedTuples as flat rows ----------------------------------------------------------------

@functools.cache
def _nested(cls) -> dict[str, type]:
    """Fields of NamedTuple ``cls`` that are NamedTuples themselves (from its annotations)."""
    hints = typing.get_type_hints(cls)
    return {f: t for f, t in hints.items() if isinstance(t, type) and issubclass(t, tuple)
            and hasattr(t, '_fields')}


@functools.cache
def flat_fields(cls) -> tuple[tuple[str, ...], ...]:
    """Paths of the float leaves of NamedTuple ``cls`` (nested NamedTuples expanded)."""
    sub = _nested(cls)
    out: list[tuple[str, ...]] = []
    for f in cls._fields:
        if f in sub:
            out += [(f, *p) for p in flat_fields(sub[f])]
        else:
            out.append((f,))
    return tuple(out)


def flatten(value) -> list[float]:
    """Return the float leaves of a (nested) NamedTuple, in :func:`flat_fields` order."""
    out: list[float] = []
    for v in value:
        if isinstance(v, tuple):
            out += flatten(v)
        else:
            out.append(float(v))
    return out


def unflatten(cls, row) -> tuple:
    """Inverse of :func:`flatten` for NamedTuple ``cls``."""
    it = iter(row)
    return _build(cls, it)


def _build(cls, it):
    sub = _nested(cls)
    return cls(*(_build(sub[f], it) if f in sub else next(it) for f in cls._fields))


def _row_expr(cls, cell: str, start: int = 0) -> tuple[str, int]:
    """Source building NamedTuple ``cls`` from ``cell.format(k)``, k = start, start + 1, ..."""
    sub = _nested(cls)
    args = []
    k = start
    for f in cls._fields:
        if f in sub:
            e, k = _row_expr(sub[f], cell, k)
        else:
            e, k = cell.format(k), k + 1
        args.append(e)
    return f'{cls.__name__}({", ".join(args)})', k


# --- generation ------------------------------------------------------------------------------

def _formula_quals() -> dict[int, str]:
    return {id(fn): q for q, fn in specialize._functions()[1].items()}


def _is_step(obj) -> bool:
    """Whether ``obj`` is a step function (a function of the step modules)."""
    return isinstance(obj, FunctionType) and obj.__module__.startswith(_STEP_MODULES)


def _params(fn: FunctionType) -> list[str]:
    return list(inspect.signature(fn).parameters)


class _Collector:
    """Step functions reachable from the roots, the formula kernels and records they use."""

    def __init__(self, update: FunctionType) -> None:
        self.update = update
        self.steps: dict[str, FunctionType] = {}        # generated name -> function
        self.names: dict[int, str] = {}                  # id(function) -> generated name
        self.formulas: dict[str, str] = {}               # qualified formula -> kernel name
        self.records: dict[str, type] = {}               # NamedTuple classes used
        self._quals = _formula_quals()

    def name_of(self, fn: FunctionType) -> str:
        if id(fn) not in self.names:
            short = fn.__module__.rsplit('.', 1)[-1]
            name = f'_w_{short}_{fn.__name__}'
            self.names[id(fn)] = name
            self.steps[name] = fn
            self._walk(fn)
        return self.names[id(fn)]

    def formula(self, qual: str) -> str:
        return self.formulas.setdefault(qual, '_k_' + qual.replace('.', '_'))

    def _walk(self, fn: FunctionType) -> None:
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
        fdef = tree.body[0]
        where = f'{inspect.getsourcefile(fn)}: {fn.__qualname__}'
        specialize.check_subset(fdef, where)
        params = set(_params(fn))
        for n in ast.walk(fdef):
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Name):
                self._call(fn, n.func.id, params, where, n)

    def _call(self, fn, name, params, where, node) -> None:
        if name in params:
            if name == 'update':
                self.name_of(self.update)
            elif name in HOOK_KERNELS:
                self.formula(HOOK_KERNELS[name])
            elif name not in LAW_HOOKS:
                raise specialize.SpecializeError(f'{where}: calls its argument {name!r}')
            return
        obj = fn.__globals__.get(name, getattr(builtins, name, None))
        if name in _BUILTINS and obj is getattr(builtins, name):
            return
        if id(obj) in self._quals:
            self.formula(self._quals[id(obj)])
        elif _is_step(obj):
            self.name_of(obj)
        elif isinstance(obj, type) and issubclass(obj, tuple) and hasattr(obj, '_fields'):
            self.records[name] = obj
        else:
            raise specialize.SpecializeError(
                f'{where}, line {node.lineno}: call of {name!r} is not a step function, a '
                'formula function, a hook or a NamedTuple')


class _Transform(ast.NodeTransformer):
    """Bind the hooks and the mode of one step function (see the module docstring)."""

    def __init__(self, fn: FunctionType, fdef: ast.FunctionDef, col: _Collector,
                 kernel_p: dict) -> None:
        self.fn, self.col, self.kernel_p = fn, col, kernel_p
        self.params = set(_params(fn))
        self.local = specialize._locals(fdef)

    def _callee_args(self, callee: FunctionType, args: list) -> list:
        names = _params(callee)
        return [a for a, p in zip(args, names, strict=False) if p not in DROPPED]

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if not isinstance(node.func, ast.Name):
            return node
        name = node.func.id
        args = node.args
        if name in self.params:
            if name == 'update':
                target = self.col.update
                return ast.Call(ast.Name(self.col.name_of(target), ast.Load()),
                                self._callee_args(target, args), [])
            if name in LAW_HOOKS:
                return ast.Call(ast.Name('_h_law', ast.Load()), args, [])
            qual = HOOK_KERNELS[name]
            kname = self.col.formula(qual)
            return ast.Call(ast.Name(kname, ast.Load()),
                            args if self.kernel_p[qual] else args[1:], [])
        obj = self.fn.__globals__.get(name)
        if obj is None:
            return node
        quals = self.col._quals
        if id(obj) in quals:
            qual = quals[id(obj)]
            if args and ast.unparse(args[0]) == 'backend.PY':     # the plain-float backend
                args = args[1:]
            return ast.Call(ast.Name(self.col.formulas[qual], ast.Load()), args, [])
        if _is_step(obj):
            return ast.Call(ast.Name(self.col.name_of(obj), ast.Load()),
                            self._callee_args(obj, args), [])
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if not isinstance(node.ctx, ast.Load) or node.id in self.local:
            return node
        obj = self.fn.__globals__.get(node.id)
        if isinstance(obj, (int, float)) and not isinstance(obj, bool):
            return ast.Constant(float(obj))
        if isinstance(obj, tuple) and hasattr(obj, '_fields'):       # a NamedTuple constant
            self.col.records[type(obj).__name__] = type(obj)
            return ast.parse(_literal(obj), mode='eval').body
        return node


def _literal(value) -> str:
    args = ', '.join(_literal(v) if isinstance(v, tuple) else repr(float(v)) for v in value)
    if isinstance(value, tuple) and hasattr(value, '_fields'):
        return f'{type(value).__name__}({args})'
    raise specialize.SpecializeError(f'constant {value!r} is not a NamedTuple of floats')


def _step_source(fn: FunctionType, name: str, col: _Collector, mode: Mode,
                 kernel_p: dict) -> str:
    fdef = ast.parse(textwrap.dedent(inspect.getsource(fn))).body[0]
    for n in ast.walk(fdef):
        if (isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
                and n.value.id == 'P'):
            raise specialize.SpecializeError(f'{fn.__qualname__}: reads P.{n.attr}; pass it '
                                             'in the model Const instead')
    fdef.name = name
    fdef.decorator_list = []
    fdef.returns = None
    fdef.args.args = [a for a in fdef.args.args if a.arg not in DROPPED]
    for a in fdef.args.args:
        a.annotation = None
    fdef.body = [st for st in fdef.body if not (isinstance(st, ast.Expr)
                                                and isinstance(st.value, ast.Constant))]
    _Transform(fn, fdef, col, kernel_p).visit(fdef)
    specialize._Specialiser(None, mode, {}, None).visit(fdef)    # M.x -> constant, fold
    ast.fix_missing_locations(fdef)
    return ast.unparse(fdef)


def generate(spec: StepSpec) -> str:
    """Source of the step module of ``spec`` (see the module docstring)."""
    cls = _model_class(spec.model)
    col = _Collector(cls.update)
    root = col.name_of(base.wheel_step)
    vroot = col.name_of(vertical.vertical_load)
    # the Magic Formula of the mode: phi is given exactly with turn slip (E144)
    law = kernels.solve_spec_of(spec.structure, spec.mode, True, spec.mode.turn_slip,
                                _FORCE_IDX)
    fns, used, kernel_p = [], set(), {}
    funcs = specialize._functions()[1]
    for qual, kname in list(col.formulas.items()):
        inputs = tuple(p for p in _params(funcs[qual]) if p not in ('xp', 'P', 'M'))
        k = kernels.KernelSpec(qual, spec.mode, inputs, (), None, spec.structure)
        fn, u = kernels.kernel_function(k, kname)
        kernel_p[qual] = fn.args.args[:1] != [] and fn.args.args[0].arg == 'P'
        fns.append(ast.unparse(fn))
        used |= u
    lfn, u = kernels.kernel_function(law, '_k_law')
    used |= u
    collected = list(col.steps.items())
    steps = [_step_source(fn, name, col, spec.mode, kernel_p) for name, fn in collected]
    if len(col.steps) != len(collected):     # the transform met a call the walk did not
        raise specialize.SpecializeError('a step function was reached only while generating')
    state_cls, const_cls = type(cls.initial), cls.Const
    rec = {**col.records, 'Forces': Forces, state_cls.__name__: state_cls,
           const_cls.__name__: const_cls, 'VerticalConst': vertical.VerticalConst}
    for c in list(rec.values()):
        rec.update({t.__name__: t for t in _nested(c).values()})
    imports = sorted({(c.__module__, n) for n, c in rec.items()})
    jit = f'@{kernels._JIT})'
    ip = kernels.layout().index['INFLPRES']
    nf = len(Forces._fields)
    phi = ', phi' if spec.mode.turn_slip else ''
    fin = ', '.join(f'_fin(r[{j}])' for j in range(nf))
    whole = ', '.join(f'r[{j}]' for j in range(nf))
    total = ' + '.join(f'r[{j}]' for j in range(nf))
    law_src = [
        f"@{kernels._JIT}, inline='always')",
        'def _fin(x):',
        '    return x if x - x == 0.0 else 0.0',
        '',
        '',
        jit,
        'def _h_law(P, Fz, kappa, alpha, gamma, phit, Vx, omega, phi):',
        '    """The law hook: the Magic Formula of the mode, non-finite fields zeroed."""',
        f'    r = _k_law(P, Fz, kappa, alpha, gamma, phit, Vx, P[{ip}], omega{phi})',
        f'    s = {total}',
        '    if s - s == 0.0:',
        f'        return Forces({whole})',
        f'    return Forces({fin})',
    ]
    return _module(spec, cls, (root, vroot), imports, used, fns, lfn, law_src, steps)


def _module(spec, cls, roots, imports, used, fns, lfn, law_src, steps) -> str:
    root, vroot = roots
    state_cls = type(cls.initial)
    const_cls = cls.Const
    state_expr, ns = _row_expr(state_cls, 'S[i, {}]')
    const_expr, nc = _row_expr(const_cls, 'C[i, {}]')
    vconst_expr, _ = _row_expr(vertical.VerticalConst, 'VC[i, {}]')
    init = _literal(cls.initial)
    jit = f'@{kernels._JIT})'
    out_stores = [f'        out[i, {j}] = o[{j}]' for j in range(N_OUT)]
    state_stores = [f'        S[i, {k}] = s.{".".join(p)}'
                    for k, p in enumerate(flat_fields(state_cls))]
    arr2 = 'float64[:, ::1]'
    sig = f"'boolean(float64, {', '.join([arr2] * 6)})'"
    load_sig = f"'void({arr2}, {arr2}, {arr2}, float64[:, :, :, ::1], float64[::1])'"
    lines = [
        f'"""Generated by pac2002_ros.model.transient.compiled: {spec.model} (do not edit).',
        '',
        f'mode: {spec.mode}',
        f'structural parameters: {dict(spec.structure)}',
        f'state: {ns} floats ({state_cls.__name__}); constants: {nc} ({const_cls.__name__})',
        '"""',
        'import math',
        '',
        'from numba import njit',
        '',
        *(f'from {m} import {n}' for m, n in imports),
        '',
        '_INF = math.inf',
        '_NAN = math.nan',
        '',
        *kernels.helper_sources(used),
    ]
    for src in fns:
        lines += [jit, src, '', '']
    lines += [jit, ast.unparse(lfn), '', '', *law_src, '', '']
    for src in steps:
        lines += [jit, src, '', '']
    lines += [
        jit,
        'def step(dt, U, S, PA, PO, C, out):',
        '    """One step of every wheel: inputs U (6, N); states S, outputs out updated.',
        '',
        '    Returns False, and steps nothing, when an input is not finite.',
        '    """',
        '    for i in range(U.shape[1]):',
        '        for j in range(6):',
        '            if not math.isfinite(U[j, i]):',
        '                return False',
        f'    s0 = {init}',
        '    for i in range(U.shape[1]):',
        f'        o, s = {root}(PA[i], PO[i], {const_expr}, dt, U[0, i], U[1, i], U[2, i], '
        f'U[3, i], U[4, i], U[5, i], {state_expr}, s0)',
        *out_stores,
        *state_stores,
        '    return True',
        '',
        '',
        jit,
        'def loads(X, PA, VC, T, out):',
        '    """Vertical load of every wheel from its deflection (vertical.vertical_load).',
        '',
        '    X (6, N): rho, rho_dot, gamma, omega, Fx, Fy; VC (N, n) VerticalConst rows;',
        '    T (N, 2, 3, L): the load and the bottoming table (x, y, slopes); out (N,): Fz.',
        '    """',
        '    for i in range(X.shape[1]):',
        f'        out[i] = {vroot}(PA[i], {vconst_expr}, T[i], X[0, i], X[1, i], X[2, i], '
        'X[3, i], X[4, i], X[5, i])',
        '',
        '',
        f'N_STATE = {ns}',
        f'N_CONST = {nc}',
        f'EAGER = {spec.eager!r}',
        f"SIGNATURES = {{'step': {sig}, 'loads': {load_sig}}}",
        '',
    ]
    return '\n'.join(lines)


# --- the model side --------------------------------------------------------------------------

class CompiledStep:
    """The arrays of one compiled step module for the wheels of a model."""

    def __init__(self, mod: ModuleType, model, spec: StepSpec) -> None:
        cls = type(model)
        self.spec = spec
        self._loads = mod.loads
        self._state_cls = type(cls.initial)
        self._model = model
        n = self._n = model.n_wheels
        consts, olds = model._const, model._old
        self.PA = np.stack([kernels.pack(c.P) for c in consts])
        self.PO = np.stack([kernels.pack((o or c).P) for c, o in zip(consts, olds,
                                                                        strict=True)])
        self.C = np.array([c.C for c in consts], dtype=float).reshape(n, -1)
        if self.C.shape[1] != mod.N_CONST:
            raise RuntimeError(f'{cls.__name__}: {self.C.shape[1]} constants, kernel '
                               f'{mod.N_CONST}')
        self.S = np.zeros((n, mod.N_STATE))
        self.U = np.empty((6, n))
        self._flat = self.U.reshape(-1)         # a view: U row by row
        self.out = np.empty((n, N_OUT))
        self._fn = mod.step

    def step(self, dt: float, wheel) -> list[list[float]]:
        """One step of every wheel with inputs ``wheel`` (a WheelState): TireForces rows.

        Inputs of N-element lists or (N,) arrays go straight into the input array; anything
        else (floats to broadcast, other sequences) through the model's checked columns.
        A non-finite input steps nothing and raises ModelInputError naming it.
        """
        U, n = self.U, self._n
        if isinstance(wheel, tuple) and len(wheel) == 6:
            a, b, c, d, e, f = wheel
            seq = _SEQ
            ok = (type(a) in seq and type(b) in seq and type(c) in seq and type(d) in seq
                  and type(e) in seq and type(f) in seq
                  and len(a) == len(b) == len(c) == len(d) == len(e) == len(f) == n)
        else:
            ok = False
        if ok:
            try:
                if (type(a) is list and type(b) is list and type(c) is list
                        and type(d) is list and type(e) is list and type(f) is list):
                    # one flat list: a third of the time of U[:] = wheel (the node's path)
                    self._flat[:] = [*a, *b, *c, *d, *e, *f]
                else:   # arrays: unpacking them would make a numpy scalar of every value
                    U[:] = wheel
            except (TypeError, ValueError):
                U[:] = self._model._columns(wheel)
        else:
            U[:] = self._model._columns(wheel)
        if not self._fn(dt, U, self.S, self.PA, self.PO, self.C, self.out):
            self._model._columns(wheel)          # raises, naming the non-finite input
            raise ModelInputError('inputs are not finite')    # not reached: _columns raised
        return self.out.tolist()

    def vertical_loads(self, X: np.ndarray, VC: np.ndarray, T: np.ndarray,
                       out: np.ndarray) -> None:
        """Fz of every wheel from its deflection (``vertical.vertical_load``, compiled).

        X (6, N): rho, rho_dot, gamma, omega, Fx, Fy; VC (N, n) ``VerticalConst`` rows; T
        (N, 2, 3, L) the tables (:func:`vertical_arrays`); ``out`` (N,) receives Fz [N].
        The parameters are the wheels' current ones (``PA``).
        """
        self._loads(X, self.PA, VC, T, out)

    def update_wheel(self, i: int, c, old, state) -> bool:
        """Set wheel ``i``'s parameters, previous law and state in place, if this module fits.

        Returns False (nothing changed) when the wheel now needs another step module.
        """
        key = (self.spec.mode, self.spec.structure)
        if (c.M, kernels.structure(c.P)) != key or (
                old is not None and state.tr.on > 0.0
                and (old.M, kernels.structure(old.P)) != key):
            return False
        self.PA[i] = kernels.pack(c.P)
        self.PO[i] = kernels.pack((old or c).P)
        self.C[i] = c.C
        self.S[i] = flatten(state)
        return True

    def state(self, i: int):
        """Return wheel ``i``'s state NamedTuple."""
        return unflatten(self._state_cls, self.S[i].tolist())

    def load_states(self, states) -> None:
        """Set the state arrays from per-wheel state NamedTuples."""
        self.S[:] = [flatten(s) for s in states]

    def states(self) -> list:
        """Return the per-wheel state NamedTuples."""
        return [unflatten(self._state_cls, row) for row in self.S.tolist()]


_SEQ = (list, np.ndarray)


def vertical_arrays(models) -> tuple[np.ndarray, np.ndarray]:
    """Return (VC, T) of :meth:`CompiledStep.vertical_loads` for per-wheel vertical models.

    ``models``: a ``vertical.VerticalModel`` per wheel, or None (that wheel's row is zero;
    its result is not used).  T is padded to the longest table (at least one point).
    """
    n = len(models)
    VC = np.zeros((n, len(vertical.VerticalConst._fields)))
    L = max([1, *(len(t[0]) for m in models if m is not None for t in m.tables)])
    T = np.zeros((n, 2, 3, L))
    for i, m in enumerate(models):
        if m is None:
            continue
        VC[i] = m.const
        for k, table in enumerate(m.tables):
            for j, col in enumerate(table):
                T[i, k, j, :len(col)] = col
    return VC, T


def spec_of(model) -> StepSpec | None:
    """Return the step module the wheels of ``model`` can share, or None (Python path)."""
    if not model.law.is_magic_formula() or not hasattr(type(model), 'Const'):
        return None
    keys = set()
    for c, o, s in zip(model._const, model._old, model._state, strict=True):
        keys.add((c.M, kernels.structure(c.P)))
        if o is not None and s.tr.on > 0.0:
            keys.add((o.M, kernels.structure(o.P)))
    if len(keys) != 1:
        return None
    M, struct = keys.pop()
    return StepSpec(model.name, M, struct)


def plan(model, build: bool) -> CompiledStep | None:
    """Return the compiled step of ``model``: loaded (``build``: compiled if needed) or None."""
    spec = spec_of(model)
    if spec is None:
        return None
    if build:
        mod = kernels.load(spec)
    elif kernels.ready([spec]):
        mod = kernels.load(spec)
    else:
        return None
    return CompiledStep(mod, model, spec)


__all__ = ['CompiledStep', 'StepSpec', 'flat_fields', 'flatten', 'generate', 'plan', 'spec_of',
           'unflatten', 'vertical_arrays']

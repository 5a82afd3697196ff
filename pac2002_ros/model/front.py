"""The compiled front end of ``evaluate`` / ``mfeval``: one compiled call per evaluation.

``front(Fz, kappa, alpha, gamma, phit, Vx, p, omega, P, out, flags)`` takes the eight input
rows as they are: 1-D float arrays of N values or of one value (broadcast), any strides,
read only; ``gamma``, ``phit``, ``Vx``, ``p`` and ``omega`` may be None (0, LONGVL, INFLPRES
of the packed parameters ``P`` (``kernels.pack``), 0; None costs less to pass than an array).
Into the (34, N) outputs ``out`` (one C-contiguous row per output: each field of
``steady_state.Outputs`` is a contiguous array) it, in one pass,

1. checks the inputs: returns 1 if there are no rows, an input has neither N nor 1 values
   or holds a NaN or Inf (``out`` is then garbage; the caller tells which and raises);
2. evaluates each row with the compiled Magic Formula of the mode (``kernel`` of
   ``kernels.generate``), mirrored if ``flags & 1`` (E10 on the inputs, E11 on the outputs);
3. finishes the outputs (:func:`_post_out`): the §3.15.6 muy rule if ``flags & 4``
   (the mode's ``limits``), instKya (E122) and, if ``flags & 2``, the last-resort clamp;

and returns 0.  ``front_par`` is the same with the rows in parallel (long batches, compiled on
first use, :func:`parallel`); it takes no None (a parallel loop cannot read an optional
array).  ``p`` is the pressure after the column-sum rule of spec §3.1 and ``omega`` is read
only by the module of ``omega_given``: the caller decides both, as ``steady_state._inputs``
does.

Nothing here is an equation: the module is ``kernels.generate`` of ``steady_state._solve``
(the formula source) plus the plain-Python templates of this file (and
``steady_state._inst_kya_q``), compiled as they are (all inlined but the kernel); loaded,
cached on disk and compiled eagerly through ``kernels.load`` (:class:`FrontSpec`), so a
cached start compiles nothing.  The pure-Python path of ``steady_state`` does the same steps
with numpy (``_finish``); the suite checks both identical (test_front_end.py).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
import inspect
from pathlib import Path
import textwrap
import threading
from types import ModuleType

from pac2002_ros.model import kernels, specialize
from pac2002_ros.model.steady_state import (
    _ALPHA_P,
    _FY,
    _INSTKYA,
    _KYA,
    _MIRROR_ECHO,
    _MIRROR_OUTPUTS,
    _MUY,
    Solved,
    _inst_kya_q,
)

_LOCK = threading.Lock()
_MIRROR_OUT = _MIRROR_OUTPUTS + _MIRROR_ECHO    # negated by E11 (outputs, echoed inputs)
_LONGVL = kernels.layout().index['LONGVL']       # defaults of Vx and p (None) in P
_INFLPRES = kernels.layout().index['INFLPRES']
_CONSTANTS = ('_FY', '_ALPHA_P', '_KYA', '_MUY', '_INSTKYA', '_MIRROR_OUT', '_LONGVL',
              '_INFLPRES')                      # copied into the generated module
_row_range = range      # the generated module binds range (front) or prange (front_par)


def _kernel_row(P, out, i, Fz, kappa, alpha, gamma, phit, Vx, p, omega):
    """``out[:, i] = kernel(P, Fz, ..., p[, omega])``: generated with the module (the kernel)."""
    raise NotImplementedError('generated in the front module (front.generate)')


# --- templates (plain Python, compiled as they are into the generated module) ----------------

def _bad_len(a, n):
    """Whether input ``a`` has neither n nor 1 values (None: absent, never bad)."""
    return a is not None and a.shape[0] != n and a.shape[0] != 1


def _front_check(n, Fz, kappa, alpha, gamma, phit, Vx, p, omega):
    """0 if there are rows (n > 0) and every input has n or 1 values, else 1.

    Lengths only: :func:`_front_rows` tests the values as it reads them.
    """
    if (n == 0 or _bad_len(Fz, n) or _bad_len(kappa, n) or _bad_len(alpha, n)
            or _bad_len(gamma, n) or _bad_len(phit, n) or _bad_len(Vx, n) or _bad_len(p, n)
            or _bad_len(omega, n)):
        return 1
    return 0


def _at(a, i, n, default):
    """Row i of input ``a`` (its one value if it has one; ``default`` if it is None)."""
    if a is None:
        return default
    if a.shape[0] == n:
        return a[i]
    return a[0]


def _post_out(out, limits, finite, z):
    """Finish the kernel's (34, N) outputs ``out`` in place (the numpy steps of ``_finish``).

    The §3.15.6 muy rule (if ``limits``), instKya (E122, ``_inst_kya_q``) and, if
    ``finite``, the last-resort clamp of ``steady_state._sanitize`` on the 30 outputs (needed
    only when some raw output is not finite: instKya and |muy| of finite rows are finite).
    ``z``: the sum of the raw outputs times 0 (0 when all are finite, else NaN).
    """
    n = out.shape[1]
    low, nan = 0.0, False
    for i in range(n):
        v = out[_MUY, i]
        if v != v:
            nan = True
        elif v < low:
            low = v
        if i > 0:
            out[_INSTKYA, i - 1] = _inst_kya_q(out[_FY, i - 1], out[_FY, i],
                                               out[_ALPHA_P, i - 1], out[_ALPHA_P, i],
                                               out[_KYA, i - 1])
    if n > 1:
        out[_INSTKYA, n - 1] = out[_INSTKYA, n - 2]
    elif n == 1:
        out[_INSTKYA, 0] = 0.0
    if limits and low < 0.0 and not nan:    # §3.15.6: np.min(muy) < 0 (NaN: no)
        for i in range(n):
            out[_MUY, i] = abs(out[_MUY, i])
    if finite and z != 0.0:                 # some raw value not finite: the clamp
        for j in range(30):
            for i in range(n):
                v = out[j, i]
                if v - v != 0.0:
                    out[j, i] = 0.0


def _front_rows(Fz, kappa, alpha, gamma, phit, Vx, p, omega, P, out, flags):
    """Run the front (see the module docstring); ``_row_range``: range or prange."""
    n = out.shape[1]
    if _front_check(n, Fz, kappa, alpha, gamma, phit, Vx, p, omega) != 0:
        return 1
    sg = -1.0 if flags & 1 else 1.0
    z_in = 0.0                  # inputs times 0: NaN if one is not finite
    z_out = 0.0                 # raw outputs times 0 (_kernel_row)
    for i in _row_range(n):
        fz, k, a = _at(Fz, i, n, 0.0), _at(kappa, i, n, 0.0), _at(alpha, i, n, 0.0)
        g, pt, vx = _at(gamma, i, n, 0.0), _at(phit, i, n, 0.0), _at(Vx, i, n, P[_LONGVL])
        pp, om = _at(p, i, n, P[_INFLPRES]), _at(omega, i, n, 0.0)
        z_in += ((fz * 0.0 + k * 0.0) + (a * 0.0 + g * 0.0)) + ((pt * 0.0 + vx * 0.0)
                                                               + (pp * 0.0 + om * 0.0))
        z_out += _kernel_row(P, out, i, fz, k, a * sg, g * sg, pt * sg, vx, pp, om)   # E10
        if sg < 0.0:
            for j in _MIRROR_OUT:                                           # E11
                out[j, i] = -out[j, i]
    if z_in != 0.0:
        return 1
    _post_out(out, flags & 4 != 0, flags & 2 != 0, z_out)
    return 0


def _tree_sum(terms: list[str]) -> str:
    """Source of the sum of ``terms`` as a balanced tree (independent additions)."""
    if len(terms) == 1:
        return terms[0]
    h = len(terms) // 2
    return f'({_tree_sum(terms[:h])} + {_tree_sum(terms[h:])})'


# --- generation -----------------------------------------------------------------------------

def _template(fn, name: str | None = None, rename: dict[str, str] | None = None) -> str:
    """Source of template ``fn`` without annotations, renamed, names in ``rename`` replaced."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    fdef = tree.body[0]
    if not isinstance(fdef, ast.FunctionDef) or fdef.decorator_list:
        raise specialize.SpecializeError(f'{fn.__name__}: not a plain function')
    fdef.name = name or fdef.name
    fdef.returns = None
    for a in fdef.args.args:
        a.annotation = None
    for node in ast.walk(fdef):
        if isinstance(node, ast.Name) and rename and node.id in rename:
            node.id = rename[node.id]
    return ast.unparse(fdef)


def generate(spec: FrontSpec) -> str:
    """Source of the front module of ``spec``: the solver module plus the front functions."""
    solve = spec.solve
    if solve.pick is not None or solve.inputs[:7] != kernels.SOLVE_INPUTS:
        raise specialize.SpecializeError(f'front: unsupported solver spec {solve}')
    omega = 'omega' in solve.inputs
    if solve.inputs[7:] != (('omega',) if omega else ()):
        raise specialize.SpecializeError(f'front: unsupported inputs {solve.inputs}')
    base = kernels.generate(solve)
    jit = f'@{kernels._JIT}'
    inline = f"{jit}, inline='always'"      # the kernel alone is a function call
    g = globals()
    added = {*_CONSTANTS, '_inst_kya_q', '_kernel_row', '_bad_len', '_at',
             '_front_check', '_post_out', 'front', 'front_par', '_nbt', '_ROW', '_OPT', 'EAGER'}
    clash = added & _names(base)
    if clash:
        raise specialize.SpecializeError(f'front: names {sorted(clash)} already defined')
    n_out = len(Solved._fields)
    args = 'P, Fz, kappa, alpha, gamma, phit, Vx, p' + (', omega' if omega else '')
    stores = [f'    out[{j}, i] = r[{j}]' for j in range(n_out)]
    lines = [
        base,
        '',
        '# --- the front (pac2002_ros.model.front) ---',
        'from numba import types as _nbt',
        '',
        *(f'{k} = {g[k]!r}' for k in _CONSTANTS),
        '',
        '',
        f'{inline})',
        _template(_inst_kya_q),
        '',
        '',
        f'{inline})',
        'def _kernel_row(P, out, i, Fz, kappa, alpha, gamma, phit, Vx, p, omega):',
        '    """out[:, i] = kernel(...); returns the sum of the outputs times 0 (NaN: one is not',
        '    finite)."""',
        f'    r = kernel({args})',
        *stores,
        f'    return {_tree_sum([f"r[{j}] * 0.0" for j in range(n_out)])}',
        '',
        '',
        f'{inline})',
        _template(_bad_len),
        '',
        '',
        f'{inline})',
        _template(_front_check),
        '',
        '',
        f'{inline})',
        _template(_at),
        '',
        '',
        f'{inline})',
        _template(_post_out),
        '',
        '',
        f'{jit})',
        _template(_front_rows, 'front', {'_row_range': 'range'}),
        '',
        '',
        f'{jit}, parallel=True)',
        _template(_front_rows, 'front_par', {'_row_range': 'prange'}),
        '',
        '',
        "_ROW = _nbt.Array(_nbt.float64, 1, 'A', readonly=True)",
        '_OPT = _nbt.Optional(_ROW)',
        "SIGNATURES['front'] = (_ROW,) * 3 + (_OPT,) * 5 + (_nbt.float64[::1], "
        '_nbt.float64[:, ::1], _nbt.int64)',
        "SIGNATURES['front_par'] = (_ROW,) * 8 + SIGNATURES['front'][8:]   # no None (parfor)",
        "EAGER = ('front',)",
        '',
    ]
    return '\n'.join(lines)


def _names(source: str) -> set[str]:
    """Names bound at the top level of module ``source``."""
    out: set[str] = set()
    for node in ast.parse(source).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.Assign):
            out |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            out |= {(a.asname or a.name).split('.')[0] for a in node.names}
    return out


@dataclass(frozen=True)
class FrontSpec:
    """What one front module is generated from: the solver spec (mode, omega given, structure)."""

    solve: kernels.KernelSpec
    eager = ('front',)      # what kernels.load compiles (the module's EAGER)

    def source(self) -> str:
        """Return the generated module (kernels.load writes, imports and compiles it)."""
        return generate(self)

    def digest(self) -> str:
        """Hash of the template sources (part of the disk-cache key)."""
        here = Path(__file__).parent
        return kernels.files_digest((here / 'front.py', here / 'steady_state.py'))


def load(P, M, omega_given: bool) -> ModuleType:
    """Return the front module for tyre ``P`` (its structure) and mode ``M`` (loaded once)."""
    return kernels.load(FrontSpec(kernels.solve_spec(P, M, omega_given, False)))


def parallel(mod: ModuleType):
    """Return ``front_par`` of a loaded front module, compiled (or loaded) on first use."""
    disp = mod.front_par
    if not disp.signatures:
        with _LOCK:
            if not disp.signatures:
                disp.compile(mod.SIGNATURES['front_par'])
                disp.disable_compile()
    return disp

"""Compiled (numba) kernels generated from the formula modules (issue 9; optional extra).

``pip install 'pac2002_ros[fast]'`` brings numba; without it (or with ``PAC2002_NO_NUMBA=1``)
:func:`available` is False and the pure-Python path runs unchanged.  Nothing here is a second
copy of an equation: :mod:`specialize` generates each kernel from the formula functions (one
source) for one :class:`~pac2002_ros.model.modes.Mode`, with the parameters as a run-time
float array (:func:`pack`), so

* a live change of ``scaling.*`` / ``W.mu``, or any other parameter value, is data: pack the
  new TireParams and pass the array; nothing is recompiled;
* a kernel depends only on the mode, the root function, the picked outputs, the bound
  arguments and the few *structural* parameters (tested by a statement that returns, e.g.
  ``Q_V1 == 0``; :data:`Layout.fixed`), so one compiled kernel serves every tyre of a mode.

The generated source is written to a cache directory (``$PAC2002_CACHE_DIR``, else
``$XDG_CACHE_HOME/pac2002_ros/kernels`` or ``~/.cache/pac2002_ros/kernels``) as
``k_<hash>.py``, keyed by a hash of the source and the numba version, and imported from
there; numba caches the machine code next to it (``__pycache__``, ``cache=True``), so a
second process compiles nothing; the cache is also indexed by a hash of everything the
source is generated from, so a cached start generates no source either.  Signatures are
given explicitly (eager compilation): :func:`load` compiles or loads ``kernel`` and the serial
row loop at once (the parallel loop on its first long batch, :func:`parallel`), and a call
with other argument types fails instead of compiling on the caller's thread.  Loading is
thread-safe; :func:`prefetch` compiles in a child process (numba holds the GIL while it
compiles), :func:`ready` tells whether a set of kernels is loaded.

API for a caller that must not compile on its own thread (the node's executor)::

    specs = kernels.transient_specs(params_list, turn_slip, preset, model=name)
    kernels.prefetch(specs)             # background thread: compiles in a child process
    model = make_model(name, params_list, n, turn_slip=..., preset=...)   # loads only
    # executor thread, live scaling.* / W.mu (same USE_MODE): data, never a compile
    if kernels.ready(kernels.transient_specs([P_new], turn_slip, preset)):
        model.set_params(i, P_new)

The transient models' whole step (all wheels in one call) is generated the same way, from
the per-wheel step functions of ``model/transient/`` (``transient/compiled.py``,
:class:`~pac2002_ros.model.transient.compiled.StepSpec`), and cached here too.

Semantics: IEEE arithmetic (``error_model='numpy'``: x/0 = ±Inf, sqrt(-1) = NaN), i.e. the
numpy backend's, which the plain-float path falls back to on an overflow; callers sanitise
non-finite outputs exactly as on the Python path.
"""

from __future__ import annotations

import ast
import dataclasses
from dataclasses import dataclass
import functools
import hashlib
import importlib.util
import inspect
import os
from pathlib import Path
import sys
import tempfile
import textwrap
import threading
from types import FunctionType, ModuleType

import numpy as np

from pac2002_ros.model import backend, extras, specialize
from pac2002_ros.model.keys import SCALING_NAMES
from pac2002_ros.model.modes import Mode

ENV_DISABLE = 'PAC2002_NO_NUMBA'
ENV_CACHE = 'PAC2002_CACHE_DIR'
PARALLEL_N = 4096   # rows from which the batch loop runs in parallel (prange, all cores)
_JIT = "njit(cache=True, error_model='numpy', nogil=True"
# backend helpers the kernels call: their plain-float source is compiled as it is
_HELPERS = ('div', 'fmax', 'fmin', 'clip', 'sgn', 'sgnp', 'cos_atan', 'log10', 'sqrt', 'acos')
_AS_MATH = {'sin': 'sin', 'cos': 'cos', 'tan': 'tan', 'atan': 'atan', 'atan2': 'atan2',
            'exp': 'exp'}


@functools.lru_cache(maxsize=1)
def _numba():
    try:
        import numba
    except ImportError:
        return None
    return numba


_ENABLED: list[bool | None] = [None]   # None: decide from the environment on first use


def available() -> bool:
    """Whether the compiled path is used: numba importable and ``PAC2002_NO_NUMBA`` unset.

    Decided once per process (see :func:`set_enabled` for tests).
    """
    on = _ENABLED[0]
    if on is None:
        on = _ENABLED[0] = (os.environ.get(ENV_DISABLE, '') in ('', '0')
                            and _numba() is not None)
    return on


def set_enabled(on: bool | None) -> bool:
    """Force the compiled path on (if numba is importable) or off; None: from the environment.

    Returns the previous setting.  For tests, which run both paths.
    """
    prev = available()
    _ENABLED[0] = None if on is None else bool(on) and _numba() is not None
    return prev


# --- parameters as data ---------------------------------------------------------------------

@dataclass(frozen=True)
class Layout:
    """Where each parameter lives in the run-time array of :func:`pack`.

    ``index``: float fields of TireParams by name; ``derived``: the slots of the
    parameter-only helpers (``q_a`` -> 2 slots, ``q_fz1`` -> 1), evaluated by :func:`pack`;
    ``fixed``: structural parameters, folded into the kernel (part of its key).
    """

    names: tuple[str, ...]
    index: dict
    derived: dict
    fixed: frozenset[str]
    size: int


def _structural() -> frozenset[str]:
    """Parameters tested by an ``if`` whose branch returns (their value shapes the code).

    A scaling factor there would make a live value a compile-time constant: refused.
    """
    _, funcs = specialize._functions()
    out: set[str] = set()
    for qual, fn in funcs.items():
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
        for n in ast.walk(tree):
            if isinstance(n, ast.If) and any(isinstance(m, ast.Return) for b in (n.body, n.orelse)
                                             for st in b for m in ast.walk(st)):
                for a in ast.walk(n.test):
                    if (isinstance(a, ast.Attribute) and isinstance(a.value, ast.Name)
                            and a.value.id == 'P'):
                        if a.attr in SCALING_NAMES:
                            raise specialize.SpecializeError(
                                f'{qual}: the live scaling factor {a.attr} decides a return')
                        out.add(a.attr)
    return frozenset(out)


@functools.lru_cache(maxsize=1)
def layout() -> Layout:
    """Return the parameter layout of the kernels (float fields in TireParams order, derived)."""
    from pac2002_ros.model.params import TireParams

    names = tuple(f.name for f in dataclasses.fields(TireParams) if f.type in (float, int))
    index = {n: i for i, n in enumerate(names)}
    derived = {'q_a': (len(names), len(names) + 1), 'q_fz1': (len(names) + 2,)}
    if set(derived) != set(specialize._PARAM_ONLY):
        raise specialize.SpecializeError('kernels.layout: derived slots must match _PARAM_ONLY')
    return Layout(names, index, derived, _structural(), len(names) + 3)


_PACKED: dict[int, tuple] = {}


def pack(P) -> np.ndarray:
    """Return the run-time parameter array of ``P`` (C-contiguous float64; do not write).

    Cached per object (TireParams are frozen): repeated calls with one object cost a lookup.
    """
    hit = _PACKED.get(id(P))
    if hit is not None and hit[0] is P:
        return hit[1]
    L = layout()
    arr = np.empty(L.size)
    arr[:len(L.names)] = _getter()(P)
    qa1, qa2 = extras.q_a(P)                                            # E113
    arr[L.derived['q_a'][0]], arr[L.derived['q_a'][1]] = qa1, qa2
    arr[L.derived['q_fz1'][0]] = extras.q_fz1(P)                        # E115
    if len(_PACKED) > 256:
        _PACKED.clear()
    _PACKED[id(P)] = (P, arr)
    return arr


@functools.lru_cache(maxsize=1)
def _getter():
    import operator

    return operator.attrgetter(*layout().names)


def structure(P) -> tuple:
    """Values of the structural parameters of ``P`` (part of a kernel's key)."""
    return tuple((n, float(getattr(P, n))) for n in _fixed_names())


@functools.lru_cache(maxsize=1)
def _fixed_names() -> tuple[str, ...]:
    return tuple(sorted(layout().fixed))


class _Fixed:
    """Stand-in for TireParams with only the structural values (what a kernel may fold)."""

    def __init__(self, values: tuple) -> None:
        for n, v in values:
            setattr(self, n, v)
        self.source = 'compiled'


# --- generation -----------------------------------------------------------------------------

@dataclass(frozen=True)
class KernelSpec:
    """What one kernel module is generated from.

    ``root``: qualified formula function; ``inputs``: its float arguments in call order (the
    batch rows); ``bind``: other arguments bound (``None``/``False``) or dropped (xp, M);
    ``pick``: output indices (None: all); ``structure``: see :func:`structure`.
    """

    root: str
    mode: Mode
    inputs: tuple[str, ...]
    bind: tuple[tuple[str, object], ...]
    pick: tuple[int, ...] | None
    structure: tuple


def _helper_source(name: str) -> str:
    fn: FunctionType = getattr(backend, f'_py_{name}')
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
    fdef = tree.body[0]
    fdef.name = f'_xp_{name}'
    fdef.returns = None
    for a in fdef.args.args:
        a.annotation = None
    return f'@{_JIT}, inline="always")\n' + ast.unparse(fdef)


def kernel_function(spec: KernelSpec, name: str = 'kernel') -> tuple[ast.FunctionDef, set[str]]:
    """Return the fused function of ``spec`` named ``name`` and the backend helpers it calls.

    Its arguments are ``(P, *spec.inputs)``, or ``spec.inputs`` alone when the root takes no
    parameters (e.g. ``turn_slip.spin_bracket``).
    """
    bind = {k: (specialize.GIVEN if v == 'given' else v) for k, v in spec.bind}
    module, namespace, ambiguous, fname = specialize._generate(
        _Fixed(spec.structure), spec.mode, spec.pick, spec.root, layout(), bind)
    fn = next(f for f in module.body if f.name == fname)
    have = [a.arg for a in fn.args.args]
    takes_p = 'P' in have
    keep = {'P', *spec.inputs}
    if not set(spec.inputs) <= set(have):
        raise specialize.SpecializeError(f'{spec.root}: inputs {spec.inputs} not in {have}')
    dropped = set(have) - keep - {'xp', 'M'} - set(bind)
    if dropped:
        raise specialize.SpecializeError(f'{spec.root}: arguments {sorted(dropped)} unbound')
    fn.args = ast.arguments(posonlyargs=[], args=[*([ast.arg('P')] if takes_p else []),
                                                  *(ast.arg(a) for a in spec.inputs)],
                            kwonlyargs=[], kw_defaults=[], defaults=[])
    fn.name = name
    fn.body = [st for st in fn.body if not (isinstance(st, ast.Expr)
                                            and isinstance(st.value, ast.Constant))]
    used: set[str] = set()
    local = specialize._locals(fn)

    class _Resolve(ast.NodeTransformer):
        def visit_Name(self, node):
            if not isinstance(node.ctx, ast.Load) or node.id in local:
                return node
            if node.id in ambiguous:
                raise specialize.SpecializeError(
                    f'{spec.root} reads {node.id}, defined differently in two formula modules')
            if node.id.startswith('_xp_') and node.id[4:] in _AS_MATH:
                return ast.Attribute(ast.Name('math', ast.Load()), _AS_MATH[node.id[4:]],
                                     ast.Load())
            if node.id.startswith('_xp_') and node.id[4:] in _HELPERS:
                used.add(node.id[4:])
                return node
            v = namespace.get(node.id)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                return ast.Constant(float(v))
            return node

    _Resolve().visit(fn)
    ast.fix_missing_locations(fn)
    specialize.check_subset(fn, f'kernel {spec.root}', generated=True,
                            allowed_calls=frozenset({'abs', 'range', *(f'_xp_{h}' for h in
                                                                       used)}),
                            allowed_names=frozenset({'math', 'abs', 'range',
                                                           *(f'_xp_{h}' for h in used)}))
    return fn, used


def helper_sources(used: set[str]) -> list[str]:
    """Source of the backend helpers ``used`` by kernels (compiled inline)."""
    return [_helper_source(h) + '\n' for h in sorted(used)]


def generate(spec: KernelSpec) -> str:
    """Source of the kernel module of ``spec``: ``kernel``, and without a pick the row loops.

    ``batch(X, P, out)`` (serial) and ``batch_par`` (prange over rows) evaluate the columns
    of X (inputs, N) into the rows of out (N, outputs): one row of outputs written at once.
    """
    fn, used = kernel_function(spec)
    ret = fn.body[-1]
    if not (isinstance(ret, ast.Return) and isinstance(ret.value, ast.Tuple)):
        raise specialize.SpecializeError(f'{spec.root}: kernel must end in `return (...)`')
    n_out = len(ret.value.elts)
    nin = len(spec.inputs)
    arg_sig = ', '.join(['float64[::1]'] + ['float64'] * nin)
    rows = ', '.join(f'X[{j}, i]' for j in range(nin))
    stores = '\n'.join(f'        out[i, {j}] = r[{j}]' for j in range(n_out))
    batch_sig = "'(float64[:, ::1], float64[::1], float64[:, ::1])'"
    batch = [
        f'@{_JIT})',
        'def batch(X, P, out):',
        '    """Columns i of X (N_IN, N) -> rows i of out (N, N_OUT), serial."""',
        '    for i in range(X.shape[1]):',
        f'        r = kernel(P, {rows})',
        stores,
        '',
        '',
        f'@{_JIT}, parallel=True)',
        'def batch_par(X, P, out):',
        '    """``batch`` in parallel over rows (all cores)."""',
        '    for i in prange(X.shape[1]):',
        f'        r = kernel(P, {rows})',
        stores,
        '',
        '',
    ] if spec.pick is None else []     # a picked kernel serves single rows (the models)
    lines = [
        f'"""Generated by pac2002_ros.model.kernels from {spec.root} (do not edit).',
        '',
        f'mode: {spec.mode}',
        f'inputs: {", ".join(spec.inputs)}; bound: {dict(spec.bind)}; pick: {spec.pick}',
        f'structural parameters: {dict(spec.structure)}; outputs: {n_out}',
        '"""',
        'import math',
        '',
        'from numba import njit, prange',
        '',
        '_INF = math.inf',
        '_NAN = math.nan',
        '',
        *helper_sources(used),
        f"@{_JIT}, inline='never')",
        ast.unparse(fn),
        '',
        '',
        f'N_OUT = {n_out}',
        f'N_IN = {nin}',
        '',
        '',
        *batch,
        f"SIGNATURES = {{'kernel': '({arg_sig})', 'batch': {batch_sig}}}",
        '',
    ]
    return '\n'.join(lines)


# --- cache and loading ----------------------------------------------------------------------

def cache_dir() -> Path:
    """Directory of the generated kernel modules (created; a writable fallback if needed)."""
    env = os.environ.get(ENV_CACHE)
    if env:
        base = Path(env)
    else:
        xdg = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
        base = Path(xdg) / 'pac2002_ros' / 'kernels'
    for d in (base, Path(tempfile.gettempdir()) / f'pac2002_ros-kernels-{os.getuid()}'):
        try:
            d.mkdir(parents=True, exist_ok=True)
            if os.access(d, os.W_OK):
                return d
        except OSError:
            continue
    raise OSError(f'no writable kernel cache directory (tried {base}); set {ENV_CACHE}')


_LOCK = threading.Lock()
_LOADED: dict[KernelSpec, ModuleType] = {}
_SPEC_LOCKS: dict[KernelSpec, threading.Lock] = {}


def _import(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    return mod


def _eager(mod: ModuleType, names: tuple[str, ...] = ('kernel', 'batch')) -> None:
    """Compile (or load from the disk cache) functions of ``mod`` for their signatures.

    ``batch_par`` (the parallel row loop) is compiled on first use (:func:`parallel`): only
    long batches need it, and its compilation is the slowest.
    """
    for fname in names:
        if not hasattr(mod, fname):
            continue
        sig = mod.SIGNATURES['batch' if fname.startswith('batch') else fname]
        disp = getattr(mod, fname)
        disp.compile(sig)
        disp.disable_compile()      # other argument types fail loudly, never compile late


def load(spec: KernelSpec) -> ModuleType:
    """Return the compiled module of ``spec``: generated, written, imported and compiled once.

    Thread-safe; the first call per spec in a process costs a disk-cache load (~0.1-1 s) or,
    the first time on a machine, a numba compilation (seconds).  Raises RuntimeError when
    numba is not available.
    """
    mod = _LOADED.get(spec)
    if mod is not None:
        return mod
    if not available():
        raise RuntimeError('compiled kernels need numba (pip install "pac2002_ros[fast]")')
    with _LOCK:
        lock = _SPEC_LOCKS.setdefault(spec, threading.Lock())
    with lock:
        mod = _LOADED.get(spec)
        if mod is not None:
            return mod
        path = _write(spec)
        mod = _import(path, f'pac2002_ros._kernels.{path.stem}')
        _eager(mod, getattr(mod, 'EAGER', ('kernel', 'batch')))
        _LOADED[spec] = mod
        return mod


def parallel(mod: ModuleType):
    """Return the parallel row loop ``batch_par`` of a loaded module, compiled on first use."""
    disp = mod.batch_par
    if not disp.signatures:
        with _LOCK:
            if not disp.signatures:
                _eager(mod, ('batch_par',))
    return disp


_PATHS: dict[KernelSpec, Path] = {}


def _write(spec: KernelSpec) -> Path:
    """Generate the module of ``spec`` into the cache directory (once); return its path."""
    path = _PATHS.get(spec)
    if path is not None and path.exists():
        return path
    # index by what the source is generated from: a cached start generates nothing
    extra = spec.digest() if hasattr(spec, 'digest') else ''
    key = hashlib.sha256((repr(spec) + _inputs_digest() + extra).encode()).hexdigest()[:24]
    index = cache_dir() / f'spec_{key}.txt'
    try:
        path = cache_dir() / index.read_text().strip()
        if path.is_file():
            _PATHS[spec] = path
            return path
    except OSError:
        pass
    source = spec.source() if hasattr(spec, 'source') else generate(spec)
    digest = hashlib.sha256((source + _numba().__version__ + sys.version).encode())
    path = cache_dir() / f'k_{digest.hexdigest()[:20]}.py'
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f'.{os.getpid()}.{threading.get_ident()}.tmp')
        tmp.write_text(source)
        os.replace(tmp, path)
    tmp = index.with_suffix(f'.{os.getpid()}.{threading.get_ident()}.tmp')
    tmp.write_text(path.name)
    os.replace(tmp, index)
    _PATHS[spec] = path
    return path


@functools.cache
def files_digest(paths: tuple[Path, ...]) -> str:
    """SHA-256 of the files ``paths``: what a generated module's ``digest()`` adds to its key."""
    h = hashlib.sha256()
    for path in paths:
        h.update(Path(path).read_bytes())
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def _inputs_digest() -> str:
    """Hash of every source a kernel is generated from (formula modules, generator, numba)."""
    from pac2002_ros.model import keys, modes, params

    mods = [*specialize._functions()[0].values(), specialize, backend, keys, modes, params,
            sys.modules[__name__]]
    h = hashlib.sha256((_numba().__version__ + sys.version).encode())
    for mod in mods:
        h.update(Path(inspect.getsourcefile(mod)).read_bytes())
    return h.hexdigest()


def prefetch(specs, timeout_s: float = 600.0) -> None:
    """Compile the kernels of ``specs`` into the disk cache in a child process.

    For a caller whose own threads must keep running (the node): numba's compiler holds the
    GIL for most of a compilation, so compiling on a background thread of the node would
    still stall its executor in slices.  After ``prefetch``, :func:`load` in this process
    is a disk-cache load.  Kernels already loaded here are skipped.
    """
    if not available():
        return
    paths = [str(path) for path, s in ((_write(s), s) for s in specs if s not in _LOADED)
             if not compiled_on_disk(path, _eager_names(s))]
    if paths:
        import subprocess

        code = ('import sys; from pac2002_ros.model.kernels import _main; '
                'sys.exit(_main(sys.argv[1:]))')
        subprocess.run([sys.executable, '-c', code, *paths],
                       check=True, timeout=timeout_s, stdout=subprocess.DEVNULL)


def _eager_names(spec) -> tuple[str, ...]:
    """Functions :func:`load` compiles for ``spec`` (the ``EAGER`` names of its module)."""
    names = getattr(spec, 'eager', None)
    if names is not None:
        return names
    return ('kernel',) if spec.pick is not None else ('kernel', 'batch')


def compiled_on_disk(path: Path, names: tuple[str, ...]) -> bool:
    """Whether numba's disk cache holds machine code for functions ``names`` of module ``path``.

    (numba writes ``__pycache__/<module>.<function>-<line>.pyXY.nbi`` index files.)
    """
    cache = path.parent / '__pycache__'
    tag = f'py{sys.version_info.major}{sys.version_info.minor}'
    return all(any(cache.glob(f'{path.stem}.{n}-*.{tag}.nbi')) for n in names)


def ready(specs) -> bool:
    """Whether every kernel of ``specs`` is loaded in this process (True without numba).

    A caller that must not compile on its thread (the node's executor) can check
    ``ready(transient_specs([P], ...))`` before ``model.set_params(i, P)``; if False, build
    off the thread (:func:`prefetch`, then :func:`load` / a new model) and swap when done.
    """
    return not available() or all(s in _LOADED for s in specs)


def transient_specs(params_list, turn_slip: bool, preset: str = 'mfeval',
                    model: str | None = None) -> list:
    """Return the kernels a transient model of these wheels loads (its law per wheel).

    With ``model`` (a name of ``transient.MODELS``) and wheels of one mode and structure:
    the compiled step of the wheels alone (``transient/compiled.py``; it holds the law).
    """
    from pac2002_ros.model.steady_state import _FORCE_IDX

    out: list = []
    modes = set()
    for P in params_list:
        use = int(P.USE_MODE)
        M = Mode.transient(turn_slip or abs(use) == 25, preset).with_use_mode(use)
        out.append(solve_spec(P, M, True, False, _FORCE_IDX))
        if M.turn_slip:
            out.append(solve_spec(P, M, True, True, _FORCE_IDX))
        modes.add((M, structure(P)))
    if model is not None and len(modes) == 1:   # the compiled step needs no law kernels
        from pac2002_ros.model.transient.compiled import StepSpec

        M, struct = modes.pop()
        return [StepSpec(model, M, struct)]
    return list(dict.fromkeys(out))


# --- the kernels the model uses -------------------------------------------------------------

SOLVE_INPUTS = ('Fz', 'kappa', 'alpha', 'gamma', 'phit', 'Vx', 'p')


def solve_spec(P, M: Mode, omega_given: bool, phi_given: bool,
               pick: tuple[int, ...] | None = None) -> KernelSpec:
    """Spec of ``steady_state._solve`` for mode ``M`` (``P``: only its structural values)."""
    return solve_spec_of(structure(P), M, omega_given, phi_given, pick)


def solve_spec_of(struct: tuple, M: Mode, omega_given: bool, phi_given: bool,
                  pick: tuple[int, ...] | None = None) -> KernelSpec:
    """:func:`solve_spec` from the structural values ``struct`` (:func:`structure`)."""
    inputs = (*SOLVE_INPUTS, *(('omega',) if omega_given else ()),
              *(('phi',) if phi_given else ()))
    bind = (('vector', False), ('omega', 'given' if omega_given else None),
            ('phi', 'given' if phi_given else None))
    return KernelSpec('steady_state._solve', M, inputs, bind, pick, struct)


_FAST: dict[tuple, tuple] = {}   # (id(M), flags, pick, structure) -> (M, module)


def steady_kernel(P, M: Mode, omega_given: bool, phi_given: bool = False,
                  pick: tuple[int, ...] | None = None) -> ModuleType:
    """Compiled module of the steady-state solver (loads or compiles it now).

    ``module.kernel(pack(P), Fz, kappa, alpha, gamma, phit, Vx, p[, omega][, phi])`` returns
    the outputs of ``steady_state._solve`` (``pick``: those indices) for one row;
    ``module.batch(X, pack(P), out)`` / :func:`parallel` evaluate the columns of X
    (inputs, N) into the rows of out (N, outputs).
    """
    key = (id(M), omega_given, phi_given, pick, *(getattr(P, n) for n in _fixed_names()))
    hit = _FAST.get(key)
    if hit is not None and hit[0] is M:
        return hit[1]
    mod = load(solve_spec(P, M, omega_given, phi_given, pick))
    if len(_FAST) > 512:
        _FAST.clear()
    _FAST[key] = (M, mod)
    return mod


def root_kernel(P, M: Mode, root: str, inputs: tuple[str, ...]) -> ModuleType:
    """Compiled module of formula function ``root`` with float arguments ``inputs``."""
    return load(KernelSpec(root, M, inputs, (), None, structure(P)))


def _main(paths: list[str]) -> int:
    """Compile generated module files into the disk cache (the child of :func:`prefetch`)."""
    for path in paths:
        mod = _import(Path(path), f'pac2002_ros._kernels.{Path(path).stem}')
        _eager(mod, getattr(mod, 'EAGER', ('kernel', 'batch')))
    return 0


__all__ = ['PARALLEL_N', 'KernelSpec', 'Layout', 'available', 'cache_dir', 'generate',
           'layout', 'load', 'pack', 'prefetch', 'ready', 'root_kernel', 'steady_kernel',
           'structure', 'transient_specs']

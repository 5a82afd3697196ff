"""The benchmark scripts import (they are not run here: bench/ prints numbers, see README)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
import sys

import pytest

BENCH = Path(__file__).resolve().parents[1] / 'bench'
SCRIPTS = sorted(p.stem for p in BENCH.glob('*.py'))


@pytest.mark.parametrize('name', SCRIPTS)
def test_bench_script_imports(name, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCH))
    spec = importlib.util.spec_from_file_location(f'_bench_{name}', BENCH / f'{name}.py')
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, mod)
    spec.loader.exec_module(mod)
    assert callable(getattr(mod, 'main', None)), f'{name}.py has no main()'

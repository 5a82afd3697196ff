"""The core installs and runs without ROS: import it in a subprocess where ROS cannot load.

Each probe runs in a fresh interpreter with ``sys.modules[name] = None`` for the ROS
packages, so any import of them, direct or transitive, raises ImportError. The core must also
leave the optional extras (scipy: ``fit``, matplotlib: ``plot``) unimported until they are
used, because ``install_requires`` is numpy only.

A module that does not exist yet is skipped; one that exists and fails to import fails.
"""

import importlib.util
from pathlib import Path
import subprocess
import sys
import textwrap

import pytest

ROS_MODULES = (
    'rclpy', 'std_msgs', 'geometry_msgs', 'rcl_interfaces', 'builtin_interfaces',
    'rosgraph_msgs', 'rosidl_runtime_py', 'ament_index_python',
)
EXTRAS = ('scipy', 'matplotlib')

# module -> must it also leave the extras unimported?
CORE = {
    'pac2002_ros': True,
    'pac2002_ros.errors': True,
    'pac2002_ros.resources': True,
    'pac2002_ros.model': True,
    'pac2002_ros.model.transient': True,
    'pac2002_ros.scenarios': True,
    'pac2002_ros.cli': True,
    'pac2002_ros.__main__': True,
    'pac2002_ros.wheel_inputs': True,   # the node's and vehicle_sim's wheel pipeline
    'pac2002_ros.wheels': True,
    'pac2002_ros.vehicle.tires': True,
    'pac2002_ros.fit': False,  # the fit extra: scipy allowed, ROS not
    'pac2002_ros.plot': False,  # the plot extra: matplotlib allowed, ROS not
}


def _package_dir() -> Path:
    spec = importlib.util.find_spec('pac2002_ros')  # top level only: imports nothing
    assert spec is not None, 'pac2002_ros is not installed'
    assert spec.submodule_search_locations, 'pac2002_ros is not a package'
    return Path(next(iter(spec.submodule_search_locations)))


def _exists(module: str) -> bool:
    rel = Path(*module.split('.')[1:])
    base = _package_dir() / rel
    return (base / '__init__.py').is_file() or base.with_suffix('.py').is_file()


def _run_probe(body: str) -> subprocess.CompletedProcess:
    code = textwrap.dedent(f"""
        import sys
        for _name in {ROS_MODULES!r}:
            sys.modules[_name] = None  # `import {{_name}}` now raises ImportError
    """) + textwrap.dedent(body)
    return subprocess.run(
        [sys.executable, '-c', code],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.parametrize('module', list(CORE))
def test_imports_without_ros(module):
    needs = 'pac2002_ros.cli' if module == 'pac2002_ros.__main__' else module
    if module != 'pac2002_ros' and not _exists(needs):
        pytest.skip(f'{needs} does not exist yet')
    proc = _run_probe(f"""
        import importlib
        importlib.import_module({module!r})
        if {CORE[module]!r}:
            loaded = sorted(m for m in sys.modules if m.split('.')[0] in {EXTRAS!r})
            if loaded:
                sys.exit('{module} imports optional extras at import time: ' + ', '.join(loaded))
    """)
    assert proc.returncode == 0, f'{module} without ROS:\n{proc.stdout}{proc.stderr}'


def test_cli_help_without_ros():
    if not _exists('pac2002_ros.cli'):
        pytest.skip('pac2002_ros.cli does not exist yet')
    proc = _run_probe("""
        import runpy
        sys.argv = ['pac2002', '--help']
        runpy.run_module('pac2002_ros', run_name='__main__', alter_sys=True)
    """)
    assert proc.returncode == 0, f'python -m pac2002_ros --help:\n{proc.stdout}{proc.stderr}'
    assert 'usage' in proc.stdout.lower()


def test_default_tire_found_without_ros():
    proc = _run_probe("""
        from pac2002_ros.resources import default_tir_path
        path = default_tir_path()
        assert path.is_file() and path.suffix == '.tir', path
        print(path)
    """)
    assert proc.returncode == 0, f'default_tir_path() without ROS:\n{proc.stdout}{proc.stderr}'

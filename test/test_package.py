"""The ament_python skeleton: package.xml, versions, console scripts, data files, resources."""

import dataclasses
import difflib
import hashlib
import importlib.metadata
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import sysconfig
from xml.etree import ElementTree
import zipfile

import pytest

import pac2002_ros
from pac2002_ros import resources

ROOT = Path(__file__).resolve().parents[1]
NAME = 'pac2002_ros'
SCRIPTS = {
    'pac2002': 'pac2002_ros.cli:main',
    'tire_node': 'pac2002_ros.node:main',
    'tire_demo': 'pac2002_ros.demo:main',
    'vehicle_sim': 'pac2002_ros.vehicle_sim:main',
}
DEFAULT_TIR = 'pac2002_235_60R16.tir'
# Git blob id of the file at jcmadsen/PacTire_Matlab@a49161e9 (README provenance line).
DEFAULT_TIR_BLOB = '124198da5f60'
CONFIGS = sorted(p.name for p in (ROOT / 'config').glob('*.yaml'))


def _package_xml() -> ElementTree.Element:
    return ElementTree.parse(ROOT / 'package.xml').getroot()


def _installed_dist() -> importlib.metadata.Distribution:
    """The distribution pip installed into this interpreter (not a checkout's egg-info)."""
    site = sysconfig.get_path('purelib')
    for dist in importlib.metadata.distributions(name=NAME, path=[site]):
        return dist
    pytest.skip(f'{NAME} is not pip-installed in {site}')


def test_package_xml():
    root = _package_xml()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == NAME
    assert root.findtext('export/build_type') == 'ament_python'
    exec_depends = {e.text for e in root.findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'geometry_msgs', 'python3-numpy'} <= exec_depends
    assert 'python3-pytest' in {e.text for e in root.findall('test_depend')}
    assert root.findtext('license')
    assert root.find('maintainer').get('email')


def test_versions_agree():
    xml_version = _package_xml().findtext('version')
    assert re.fullmatch(r'\d+\.\d+\.\d+', xml_version)
    assert pac2002_ros.__version__ == xml_version
    assert _installed_dist().version == xml_version, 'installed metadata is stale'


def test_console_scripts_declared():
    eps = _installed_dist().entry_points
    declared = {ep.name: ep.value for ep in eps if ep.group == 'console_scripts'}
    assert declared == SCRIPTS


@pytest.mark.parametrize('script', list(SCRIPTS))
def test_console_script_target_exists(script):
    module = SCRIPTS[script].split(':')[0]
    path = ROOT.joinpath(*module.split('.')).with_suffix('.py')
    assert path.is_file(), f'{script} -> {SCRIPTS[script]}: {path} is missing'


@pytest.mark.parametrize('script', list(SCRIPTS))
def test_console_script_installed(script):
    _installed_dist()
    path = Path(sysconfig.get_path('scripts')) / script
    assert path.is_file(), f'{script} is not installed on PATH ({path})'


def test_source_data_files():
    assert (ROOT / 'resource' / NAME).is_file()
    assert (ROOT / NAME / 'py.typed').is_file()
    assert (ROOT / NAME / 'data' / DEFAULT_TIR).is_file()
    assert 'default.yaml' in CONFIGS


def test_default_tire_is_the_documented_file_with_insertions_only():
    original = (ROOT / 'test' / 'data' / 'tir' / DEFAULT_TIR).read_bytes()
    blob = hashlib.sha1(b'blob %d\0' % len(original) + original).hexdigest()  # git hash-object
    assert blob.startswith(DEFAULT_TIR_BLOB), f'test copy of {DEFAULT_TIR} changed ({blob})'
    packaged = resources.default_tir_path().read_text().splitlines()
    ops = difflib.SequenceMatcher(None, original.decode().splitlines(), packaged,
                                  autojunk=False).get_opcodes()
    assert {op[0] for op in ops} == {'equal', 'insert'}, 'the packaged copy changed a line'
    added = [ln for op in ops if op[0] == 'insert' for ln in packaged[op[3]:op[4]]]
    keys = [ln.split('=')[0].strip() for ln in added if '=' in ln and not ln.startswith('!')]
    assert keys == ['FITTYP', 'Q_FZ2', 'LONGITUDINAL_STIFFNESS', 'LATERAL_STIFFNESS', 'Q_A1',
                    'Q_A2', 'PKY4']
    assert all(ln.startswith(('!', '$', '[')) or '(added' in ln for ln in added if ln.strip())


def test_default_tire_reads_without_warnings_and_evaluates_as_the_original(caplog):
    from pac2002_ros.model import params as params_module
    from pac2002_ros.model import read_tir

    params_module._LOGGED.clear()
    with caplog.at_level('WARNING', logger='pac2002_ros'):
        p = read_tir(resources.default_tir_path())
    assert p.warnings == ()
    assert caplog.records == []
    assert p.FITTYP == 6
    q = read_tir(ROOT / 'test' / 'data' / 'tir' / DEFAULT_TIR)
    assert len(q.warnings) == 2                                   # FITTYP, non-neutral defaults
    meta = {'source', 'warnings', 'defaults_used'}
    diff = [f.name for f in dataclasses.fields(p)
            if f.name not in meta and getattr(p, f.name) != getattr(q, f.name)]
    assert diff == []


PACKAGED_COPIES = ('HMMWV_Pac02Tire.tir', 'MagicFormula52_Parameters.tir', 'mf_185_80R14.tir',
                   'suv_Pac02Tire.tir')


def test_packaged_tires_are_listed_and_byte_identical_to_the_public_files():
    assert resources.list_tires() == sorted((DEFAULT_TIR, *PACKAGED_COPIES))
    for name in PACKAGED_COPIES:
        assert resources.tir_path(name).read_bytes() == \
            (ROOT / 'test' / 'data' / 'tir' / name).read_bytes(), name
    assert (ROOT / NAME / 'data' / 'TIRES.md').is_file()       # provenance and licences


def test_node_tir_file_takes_every_packaged_name():
    ros_params = pytest.importorskip('pac2002_ros.ros_params')
    for name in resources.list_tires():
        assert ros_params.resolve_tir(name) == resources.tir_path(name)


def test_resolve_tir_takes_paths_and_packaged_names(tmp_path, monkeypatch):
    assert resources.resolve_tir('') == resources.default_tir_path()
    hmmwv = resources.tir_path('HMMWV_Pac02Tire.tir')
    assert resources.resolve_tir('HMMWV_Pac02Tire.tir') == hmmwv
    assert resources.resolve_tir('HMMWV_Pac02Tire') == hmmwv
    local = tmp_path / 'HMMWV_Pac02Tire.tir'
    local.write_text('x')
    monkeypatch.chdir(tmp_path)
    assert resources.resolve_tir('HMMWV_Pac02Tire.tir') == Path(local.name)  # file first
    with pytest.raises(FileNotFoundError, match=r'nope\.tir: no such file, and not a packaged '
                       r'tire \(packaged: HMMWV_Pac02Tire\.tir, '):
        resources.resolve_tir('nope.tir')
    with pytest.raises(FileNotFoundError, match='no such file'):
        resources.resolve_tir(str(tmp_path / 'sub' / 'x.tir'))


@pytest.mark.parametrize('config', CONFIGS)
def test_config_found_and_is_ros_params_file(config):
    yaml = pytest.importorskip('yaml')
    path = resources.config_path(Path(config).stem)
    assert path.read_bytes() == (ROOT / 'config' / config).read_bytes()
    assert resources.config_path(config) == path
    doc = yaml.safe_load(path.read_text())
    assert isinstance(doc, dict)
    assert doc
    if config.startswith('vehicle_'):   # a vehicle description of vehicle_sim, not ROS params
        assert {'mass', 'wheelbase', 'tires'} <= doc.keys()
        return
    for node, body in doc.items():
        assert isinstance(body, dict), f'{config}: {node} is not a mapping'
        assert isinstance(body.get('ros__parameters'), dict), f'{config}: {node}'


def test_list_configs():
    assert resources.list_configs() == [Path(c).stem for c in CONFIGS]


@pytest.mark.parametrize('name', ['', '.', '..', '../setup.py', 'config/default.yaml'])
def test_resource_names_must_be_plain(name):
    with pytest.raises(ValueError, match='plain file name'):
        resources.config_path(name)
    with pytest.raises(ValueError, match='plain file name'):
        resources.tir_path(name)


def test_missing_resource_names_the_places_searched():
    with pytest.raises(FileNotFoundError, match=r"'no_such_config\.yaml' not found; looked in: "):
        resources.config_path('no_such_config')
    with pytest.raises(FileNotFoundError, match=r"'no_such\.tir' not found; looked in: .*data"):
        resources.tir_path('no_such.tir')


def test_readme_commands_match_ci():
    readme = (ROOT / 'README.md').read_text()
    assert 'bash .ci/demo' in readme
    assert 'bash .ci/test' in readme
    run = (ROOT / '.ci' / 'run').read_text()
    assert re.search(r'^bash \.ci/test\b', run, re.MULTILINE), '.ci/run must run bash .ci/test'


@pytest.fixture(scope='module')
def wheel(tmp_path_factory):
    """Build a wheel from a copy of the source tree (the build does not touch the checkout)."""
    src = tmp_path_factory.mktemp('src') / NAME
    shutil.copytree(
        ROOT, src,
        ignore=shutil.ignore_patterns('.git', '.venv*', 'build', 'install', 'log', '*.egg-info',
                                      '__pycache__', '.*_cache', '.hypothesis'),
    )
    out = tmp_path_factory.mktemp('wheel')
    proc = subprocess.run(
        [sys.executable, '-m', 'pip', 'wheel', '--no-deps', '--no-input', '-q', '-w', out, src],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert proc.returncode == 0, f'pip wheel failed:\n{proc.stdout}{proc.stderr}'
    (path,) = out.glob(f'{NAME}-*.whl')
    return path


@pytest.mark.slow
def test_wheel_ships_package_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = [f'{NAME}/py.typed', f'{NAME}/data/{DEFAULT_TIR}', f'{NAME}/data/TIRES.md',
              *(f'{NAME}/data/{t}' for t in PACKAGED_COPIES),
              *(f'{NAME}/data/config/{c}' for c in CONFIGS)]
    missing = [w for w in wanted if w not in names]
    assert not missing, f'{wheel.name} lacks package data {missing}'
    assert not [n for n in names if n.startswith(('test/', 'bench/'))]


@pytest.mark.slow
def test_wheel_installs_share_files(wheel):
    # setup.py data_files; an editable install skips them, so check the wheel.
    data = f"{NAME}-{_package_xml().findtext('version')}.data/data/"
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = [
        f'share/ament_index/resource_index/packages/{NAME}',
        f'share/{NAME}/package.xml',
        f'share/{NAME}/tir/{DEFAULT_TIR}', f'share/{NAME}/tir/TIRES.md',
        *(f'share/{NAME}/tir/{t}' for t in PACKAGED_COPIES),
        *(f'share/{NAME}/config/{c}' for c in CONFIGS),
    ]
    missing = [w for w in wanted if data + w not in names]
    assert not missing, f'{wheel.name} lacks data_files {missing}'


@pytest.mark.slow
def test_wheel_install_finds_data_without_ros_or_checkout(wheel, tmp_path):
    target = tmp_path / 'site'
    zipfile.ZipFile(wheel).extractall(target)  # a wheel is an importable tree
    code = ('import pac2002_ros, pac2002_ros.resources as r; '
            'print(pac2002_ros.__file__); print(r.default_tir_path()); '
            'print(r.config_path("default"))')
    env = {k: v for k, v in os.environ.items() if not k.startswith('AMENT')}
    proc = subprocess.run(
        [sys.executable, '-c', code], cwd=tmp_path, capture_output=True, text=True, timeout=60,
        check=False, env={**env, 'PYTHONPATH': str(target)},
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 3
    assert all(line.startswith(str(target)) for line in lines), lines

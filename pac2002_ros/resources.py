"""Find the packaged data: the default tire (.tir) and the ROS parameter files (config/*.yaml).

Places searched, first hit wins:

1. package data inside the installed Python package (``pac2002_ros/data/``). Wheels, pip and
   colcon installs carry the default tire there, and setup.py copies ``config/*.yaml`` to
   ``pac2002_ros/data/config/``. This needs no ROS environment (pip installs have no
   AMENT_PREFIX_PATH).
2. the source checkout the package is imported from (an editable install or a plain clone):
   ``<checkout>/config/`` next to ``package.xml``.
3. ``share/pac2002_ros/`` of an ament prefix, through ament_index_python when it is importable.
"""

from collections.abc import Iterator
from importlib import resources
import os
from pathlib import Path

PACKAGE = 'pac2002_ros'
DEFAULT_TIR = 'pac2002_235_60R16.tir'
_PACKAGE_DIR = Path(__file__).resolve().parent

__all__ = ['DEFAULT_TIR', 'config_path', 'default_tir_path', 'list_configs', 'list_tires',
           'resolve_tir', 'tir_path']


def _checkout_dir() -> Path | None:
    """Return the source checkout holding this package, or None for an installed copy."""
    root = _PACKAGE_DIR.parent
    return root if (root / 'package.xml').is_file() and (root / 'setup.py').is_file() else None


def _ament_share() -> Path | None:
    """Return share/pac2002_ros from the ament index, or None without ROS or the package."""
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(PACKAGE))
    except (LookupError, OSError, ValueError):  # not in the index / AMENT_PREFIX_PATH unset
        return None


def _search_dirs(kind: str) -> Iterator[Path]:
    """Yield the folders that may hold `kind` ('tir' or 'config') files, in search order."""
    data = resources.files(PACKAGE).joinpath('data')
    if isinstance(data, Path):  # a zip import has no real file to name
        yield data if kind == 'tir' else data / 'config'
    checkout = _checkout_dir()
    if checkout is not None and kind == 'config':
        yield checkout / 'config'
    share = _ament_share()  # last: it scans AMENT_PREFIX_PATH
    if share is not None:
        yield share / kind


def _plain(name: str, kind: str) -> str:
    """Return `name`, refusing empty names and names with directory parts."""
    if not name or Path(name).name != name or name in ('.', '..'):
        raise ValueError(f'{kind} file name must be a plain file name, got {name!r}')
    return name


def _find(kind: str, name: str) -> Path:
    """Return the first `name` in the folders of `_search_dirs(kind)`."""
    tried = []
    for folder in _search_dirs(kind):
        if (folder / name).is_file():
            return folder / name
        tried.append(str(folder))
    where = '; '.join(tried) or 'nowhere (no package data, no ament index)'
    raise FileNotFoundError(f'{kind} file {name!r} not found; looked in: {where}')


def tir_path(name: str = DEFAULT_TIR) -> Path:
    """Return the path of a tire property file shipped with the package.

    Parameters
    ----------
    name : str
        File name, e.g. ``'pac2002_235_60R16.tir'``.

    Returns
    -------
    pathlib.Path
        An existing file.

    Raises
    ------
    FileNotFoundError
        When no searched place has the file; the message lists the places.
    ValueError
        When `name` is empty or has directory parts.
    """
    return _find('tir', _plain(name, 'tir'))


def default_tir_path() -> Path:
    """Return the path of the packaged default tire, ``pac2002_235_60R16.tir``."""
    return tir_path(DEFAULT_TIR)


def list_tires() -> list[str]:
    """Return the file names of the packaged tires (first folder that has any), sorted."""
    for folder in _search_dirs('tir'):
        names = sorted(p.name for p in folder.glob('*.tir'))
        if names:
            return names
    return []


def resolve_tir(value: str | os.PathLike) -> Path:
    """Return the .tir file that a ``--tir`` option or ``tir_file`` parameter names.

    Parameters
    ----------
    value : str or os.PathLike
        ``''`` (the packaged default tire), an existing path (``~`` expanded), or the file
        name of a packaged tire (``pac2002 info --list``), with or without ``.tir``.

    Returns
    -------
    pathlib.Path
        An existing file.

    Raises
    ------
    FileNotFoundError
        When `value` is neither an existing file nor a packaged tire; the message says so
        and lists the packaged names.
    """
    text = os.fspath(value)
    if text == '':
        return default_tir_path()
    path = Path(os.path.expanduser(text))
    if path.is_file():
        return path
    if path.name == text and text not in ('.', '..'):
        for name in (text, f'{text}.tir'):
            try:
                return tir_path(name)
            except FileNotFoundError:
                pass
    raise FileNotFoundError(f'{text}: no such file, and not a packaged tire (packaged: '
                            f'{", ".join(list_tires()) or "none"})')


def config_path(name: str) -> Path:
    """Return the path of a packaged ROS parameter file.

    Parameters
    ----------
    name : str
        ``'default'`` or ``'default.yaml'`` (the ``.yaml`` suffix is optional).

    Returns
    -------
    pathlib.Path
        An existing YAML file, usable with ``--ros-args --params-file``.

    Raises
    ------
    FileNotFoundError
        When no searched place has the file; the message lists the places.
    ValueError
        When `name` is empty or has directory parts.
    """
    _plain(name, 'config')
    return _find('config', name if name.endswith('.yaml') else f'{name}.yaml')


def list_configs() -> list[str]:
    """Return the config names (without ``.yaml``) of the first folder that has any."""
    for folder in _search_dirs('config'):
        names = sorted(p.stem for p in folder.glob('*.yaml'))
        if names:
            return names
    return []

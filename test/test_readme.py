"""Every code block of README.md runs as written (issue 13), so the README cannot drift.

The blocks are extracted in document order. An HTML comment on the line before a block's
fence marks how it is checked (``<!-- readme-test: MARK -->``); without one a ``bash`` or
``python`` block is executed:

* unmarked ``bash`` / ``python``: run in one temporary folder shared by all blocks, in order
  (so a block may use the files an earlier block created), with the tools of this venv on
  PATH, loopback-only DDS and a domain of the test's range; the block must exit with 0;
* ``checkout``: the same, but run in the checkout (for ``source .venv/bin/activate``);
* ``ros``: each line is a command that starts rclpy, run on its own domain id from
  ``PAC2002_TEST_DOMAINS``. A line whose comment says "ends by itself" must end with exit
  code 0 within 120 s; any other line must still be running after ``HOLD_S`` (a node), and
  is then stopped with SIGINT (SIGKILL after 15 s as the backstop) and must end;
* ``synopsis`` (``text``): every ``pac2002 ...`` line lists exactly the options of that
  command's parser (``-h``, ``-q``, ``-v`` aside), and a choice ``a|b`` or a number written
  after an option is its parser's choices / default (the first choice is the default of an
  optional option);
* ``skip (reason)``: not run (the set-up commands themselves, a ROS installation);
* ``yaml`` blocks are parsed; unmarked ``text`` blocks and blocks without a language are
  prose (e.g. the file layout, a diagram).

Any other language fails, so that a new block gets a decision.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
HOLD_S = 6.0            # a node line must still run after this long [s]
RUN_TIMEOUT_S = 180     # a plain block [s]
MARK = re.compile(r'<!--\s*readme-test:\s*(\w+)')


def blocks() -> list[tuple[int, str, str, str]]:
    """Return (line, language, mark, code) of every fenced block of the README."""
    lines = README.read_text(encoding='utf-8').splitlines()
    out, i = [], 0
    while i < len(lines):
        m = re.match(r'^```(\S*)\s*$', lines[i])
        if not m:
            i += 1
            continue
        lang, start = m.group(1), i
        j = i + 1
        while j < len(lines) and lines[j].strip() != '```':
            j += 1
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        mark = MARK.search(lines[k]) if k >= 0 else None
        out.append((start + 1, lang, mark.group(1) if mark else '', '\n'.join(lines[i + 1:j])))
        i = j + 1
    return out


BLOCKS = blocks()


def _domains() -> list[int]:
    """Domain ids this session may use (PAC2002_TEST_DOMAINS=lo-hi, default 1-100)."""
    lo, _, hi = os.environ.get('PAC2002_TEST_DOMAINS', '1-100').partition('-')
    return list(range(int(lo), int(hi or lo) + 1))


_NEXT_DOMAIN = [os.getpid()]


def _env(domain: int | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env['PATH'] = os.pathsep.join((str(Path(sys.executable).parent), env.get('PATH', '')))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if domain is None:
        ids = _domains()
        _NEXT_DOMAIN[0] += 1
        domain = ids[_NEXT_DOMAIN[0] % len(ids)]
    env['ROS_DOMAIN_ID'] = str(domain)
    env['MPLBACKEND'] = 'Agg'
    return env


@pytest.fixture(scope='module')
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder every README block runs in, shared and in order."""
    return tmp_path_factory.mktemp('readme')


def _run(cmd: list[str], cwd: Path, timeout: float = RUN_TIMEOUT_S) -> None:
    proc = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, (f'exit {proc.returncode}\n--- stdout\n{proc.stdout[-3000:]}'
                                  f'\n--- stderr\n{proc.stderr[-3000:]}')


def _ros_line(line: str, cwd: Path) -> None:
    """Run one ROS command line (see the module docstring)."""
    ends = 'ends by itself' in line
    proc = subprocess.Popen(['bash', '-c', line], cwd=cwd, env=_env(), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        if ends:
            out, _ = proc.communicate(timeout=120)
            assert proc.returncode == 0, f'{line}: exit {proc.returncode}\n{out[-3000:]}'
            return
        try:
            out, _ = proc.communicate(timeout=HOLD_S)
            pytest.fail(f'{line}: ended after < {HOLD_S} s (exit {proc.returncode})\n'
                        f'{out[-3000:]}')
        except subprocess.TimeoutExpired:
            pass
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            pytest.fail(f'{line}: did not stop within 15 s of SIGINT')
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


def _parser_for(words: list[str]) -> argparse.ArgumentParser:
    from pac2002_ros.cli import build_parser

    parser = build_parser()
    if len(words) > 1 and words[1] in parser.get_default('_parsers'):
        return parser.get_default('_parsers')[words[1]]
    return parser


def _check_synopsis(code: str) -> None:
    for line in code.splitlines():
        if not line.startswith('pac2002 '):
            continue
        parser = _parser_for(line.split())
        actions = {o: a for a in parser._actions for o in a.option_strings if o.startswith('--')}
        written = set(re.findall(r'(?<![\w-])--[a-z][a-z0-9-]*', line))
        assert written <= set(actions), f'{line}: not options: {sorted(written - set(actions))}'
        missing = set(actions) - written - {'--help', '--quiet', '--verbose'}
        assert not missing, f'{line}: undocumented options {sorted(missing)}'
        for opt, value in re.findall(r'(--[a-z][a-z0-9-]*) ([\w.]+(?:\|[\w.]+)*)', line):
            a = actions[opt]
            if '|' in value:
                got = value.split('|')
                assert set(got) == {str(c) for c in a.choices}, f'{line}: {opt} choices'
                assert a.required or got[0] == str(a.default), f'{line}: {opt} default'
            elif re.fullmatch(r'\d+(\.\d+)?', value):
                assert float(value) == a.default, f'{line}: {opt} default is {a.default!r}'


def _id(block: tuple[int, str, str, str]) -> str:
    return f'line{block[0]}-{block[1] or "plain"}-{block[2] or "run"}'


def test_every_block_is_found_and_decided():
    assert len(BLOCKS) >= 10
    for line, lang, mark, _ in BLOCKS:
        assert mark in ('', 'skip', 'checkout', 'ros', 'synopsis'), f'line {line}: mark {mark}'
        assert lang in ('bash', 'python', 'text', 'yaml', ''), f'line {line}: language {lang!r}'


def _param(block: tuple[int, str, str, str]) -> object:
    marks = [pytest.mark.ros] if block[2] == 'ros' else []
    if block[2] == 'ros' or 'pac2002 fit ' in block[3]:
        marks.append(pytest.mark.slow)
    return pytest.param(block, marks=marks, id=_id(block))


@pytest.mark.parametrize('block', [_param(b) for b in BLOCKS])
def test_readme_block(block, workdir):
    line, lang, mark, code = block
    if mark == 'skip':
        pytest.skip(f'README line {line}: marked skip')
    if mark == 'synopsis':
        _check_synopsis(code)
        return
    if lang == 'yaml':
        yaml = pytest.importorskip('yaml')
        assert yaml.safe_load(code) is not None
        return
    if lang in ('text', ''):
        return                                                 # prose, e.g. the layout
    if mark == 'ros':
        pytest.importorskip('rclpy')
        for cmd in code.splitlines():
            if cmd.strip() and not cmd.lstrip().startswith('#'):
                _ros_line(cmd, workdir)
        return
    cwd = workdir
    if mark == 'checkout':
        venv = ROOT / '.venv'
        if Path(sys.prefix).resolve() != venv.resolve():
            pytest.skip("the tests do not run in the checkout's .venv")
        cwd = ROOT
    t0 = time.monotonic()
    if lang == 'bash':
        _run(['bash', '-euo', 'pipefail', '-c', code], cwd)
    else:
        _run([sys.executable, '-c', code], cwd)
    assert time.monotonic() - t0 < RUN_TIMEOUT_S


def test_readme_files_are_made_by_the_blocks(workdir):
    """The blocks ran in this folder (in order) and left the files the README names."""
    names = {p.name for p in workdir.iterdir()}
    if not names:
        pytest.skip('no block ran (e.g. -k selected only this test)')
    for name in ('in.csv', 'out.csv', 't1.csv', 'copy.tir'):
        assert name in names

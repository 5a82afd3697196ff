# shellcheck shell=bash
# Source this file: it makes sure <repo>/.venv exists with the package installed in editable
# mode with its test and ros extras, then activates it.
#
# The venv is created on first use (python3 -m venv; PYTHON=... picks another interpreter).
# `pip install -e '.[test,ros,sim,fast]'` runs again only when setup.py, setup.cfg, pyproject.toml or
# package.xml changed since the last install (hash kept in .venv/.pac2002-install-stamp), or
# when the package is not installed in the venv, so a re-run costs well under a second.
# PAC2002_VENV=/some/dir uses another venv location.

_pac_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_pac_venv="${PAC2002_VENV:-$_pac_root/.venv}"
_pac_stamp="$_pac_venv/.pac2002-install-stamp"
_pac_hash="$(cd "$_pac_root" && cat setup.py setup.cfg pyproject.toml package.xml | sha256sum)"
_pac_hash="${_pac_hash%% *}"

_pac_installed() {
    [ -x "$_pac_venv/bin/python" ] &&
        [ "$(cat "$_pac_stamp" 2>/dev/null)" = "$_pac_hash" ] &&
        "$_pac_venv/bin/python" -c 'import importlib.metadata as m; m.version("pac2002_ros")' \
            >/dev/null 2>&1
}

_pac_install() {
    if [ ! -x "$_pac_venv/bin/python" ]; then
        echo "venv.sh: creating $_pac_venv" >&2
        "${PYTHON:-python3}" -m venv "$_pac_venv" || return 1
    fi
    echo "venv.sh: pip install -e '.[test,ros,sim,fast]' into $_pac_venv" >&2
    # grep drops pip's notes on this machine's missing local index folders.
    (cd "$_pac_root" && "$_pac_venv/bin/python" -m pip install --quiet --no-input \
        -e '.[test,ros,sim,fast]' 2>&1 | { grep -v "^WARNING: Location 'file:" || true; }
     exit "${PIPESTATUS[0]}") || return 1
    echo "$_pac_hash" >"$_pac_stamp"
}

if ! _pac_installed; then
    mkdir -p "$(dirname "$_pac_venv")"
    # One installer at a time (several shells may start .ci/test at once); bounded wait.
    if command -v flock >/dev/null 2>&1; then
        exec {_pac_lock_fd}>"$_pac_venv.lock"
        flock -w 900 "$_pac_lock_fd" || { echo "venv.sh: lock wait timed out" >&2; return 1; }
        _pac_installed || _pac_install || { echo "venv.sh: install failed" >&2; return 1; }
        exec {_pac_lock_fd}>&-
    else
        _pac_install || { echo "venv.sh: install failed" >&2; return 1; }
    fi
fi

# shellcheck disable=SC1091
source "$_pac_venv/bin/activate"
unset -f _pac_installed _pac_install
unset _pac_root _pac_venv _pac_stamp _pac_hash _pac_lock_fd

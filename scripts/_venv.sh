# Shared by the README's commands: create (once) a virtual environment and install what it needs.
# usage: . scripts/_venv.sh DIR "PIP-INSTALL-ARGS..."
# Installs with the exact versions of constraints.txt (scripts/lock), so that a fresh machine measures with
# what the recorded numbers were measured with. Re-installs only when pyproject.toml, constraints.txt or
# the arguments changed (a stamp file records all three).
set -euo pipefail
_venv_dir=$1
_venv_args=$2
_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
_py=${PYTHON:-python3}
if ! "$_py" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' 2>/dev/null; then
    echo "wheelchair-assist needs Python >= 3.11 (found: $("$_py" --version 2>&1))" >&2
    exit 1
fi
_constraints=()
[ -f "$_root/constraints.txt" ] && _constraints=(-c "$_root/constraints.txt")
_stamp_want=$( (cat "$_root/pyproject.toml" "$_root/constraints.txt" 2>/dev/null; echo "$_venv_args") | sha256sum | cut -c1-16)
if [ ! -x "$_venv_dir/bin/python" ]; then
    echo "== creating the virtual environment $_venv_dir"
    "$_py" -m venv "$_venv_dir"
fi
if [ "$(cat "$_venv_dir/.installed" 2>/dev/null)" != "$_stamp_want" ]; then
    echo "== installing into $_venv_dir: $_venv_args"
    "$_venv_dir/bin/python" -m pip install --quiet --upgrade "pip>=25.1"
    # shellcheck disable=SC2086
    (cd "$_root" && "$_venv_dir/bin/python" -m pip install --quiet "${_constraints[@]}" $_venv_args)
    echo "$_stamp_want" > "$_venv_dir/.installed"
fi
export PATH="$_venv_dir/bin:$PATH"
export VIRTUAL_ENV="$_venv_dir"

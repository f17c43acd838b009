# Sourced by scripts/run and scripts/test: create .venv if missing and install the project into it.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$here/.venv"
stamp="$venv/.tegap-installed"
if [ ! -x "$venv/bin/python" ]; then
  echo "tegap: creating $venv" >&2
  python3 -m venv "$venv"
fi
# Reinstall when pyproject.toml changed since the last install.
if [ ! -f "$stamp" ] || [ "$here/pyproject.toml" -nt "$stamp" ]; then
  echo "tegap: installing the project into $venv" >&2
  "$venv/bin/python" -m pip install --quiet --upgrade pip >&2 || true
  "$venv/bin/python" -m pip install --quiet -e "$here[test,dask]" >&2
  touch "$stamp"
fi

#!/usr/bin/env bash
# Install matpipe's optional external tools, idempotently:
#   - LAMMPS (PyPI `lammps` wheel; Debian's `lammps` + `lammps-data` as an alternative),
#   - PySCF and spglib (PyPI),
# into a virtual environment under the project: .venv/
#
# matpipe's main pipeline needs none of them; the `xcheck` stage and its tests use them
# when present and say how to enable them (this script) when not.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=.venv
PY=${PYTHON:-python3}

if [ ! -x "$VENV/bin/python" ]; then
    echo "setup: creating $VENV"
    "$PY" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true

want() { "$VENV/bin/python" -c "import $1" >/dev/null 2>&1 && echo "setup: $1 already installed" && return 1 || return 0; }

if want lammps; then
    echo "setup: installing lammps (PyPI wheel)"
    "$VENV/bin/python" -m pip install --quiet "lammps"
fi
if want pyscf; then
    echo "setup: installing pyscf"
    "$VENV/bin/python" -m pip install --quiet "pyscf"
fi
if want spglib; then
    echo "setup: installing spglib"
    "$VENV/bin/python" -m pip install --quiet "spglib"
fi
echo "setup: done ($VENV)"

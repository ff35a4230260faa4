#!/usr/bin/env bash
# Install matpipe's optional external tools, idempotently:
#   - LAMMPS (PyPI `lammps` wheel with its MPI runtime `mpich`; the wheel ships the `lmp`
#     executable and the potential files under site-packages/lammps/share/lammps/potentials;
#     Debian's `lammps` + `lammps-data` work too and are found on PATH),
#   - PySCF and spglib (PyPI),
# into a virtual environment under the project: .venv/, and
#   - Chromium (Debian's `chromium`, through apt-get when apt is usable: root or
#     password-less sudo), which tests/report_publish.rs uses to render the report
#     headless; without it that check is skipped (a failed install is not an error).
#
# matpipe's main pipeline needs none of them; the `xcheck` stage and its tests use them
# when present and say how to enable them (this script) when not. Needs only python3
# (>= 3.8) with the venv module; rerunning it installs nothing that already works.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=.venv
PY=${PYTHON:-python3}

# Chromium first: it needs no python, and its failure is never fatal.
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
    echo "setup: chromium already installed"
elif command -v apt-get >/dev/null 2>&1; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null 2>&1 && sudo -n true >/dev/null 2>&1; then SUDO="sudo -n"; else SUDO="none"; fi
    fi
    if [ "$SUDO" = "none" ]; then
        echo "setup: chromium not found and apt-get needs root (sudo apt-get install chromium); the report's browser check will be skipped"
    else
        echo "setup: installing chromium (apt-get)"
        apt_chromium() { $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends chromium >/dev/null 2>&1; }
        if ! { apt_chromium || { $SUDO apt-get update >/dev/null 2>&1 && apt_chromium; }; }; then
            echo "setup: could not install chromium with apt-get; the report's browser check will be skipped" >&2
        fi
    fi
else
    echo "setup: chromium not found and no apt-get; the report's browser check will be skipped"
fi

if ! command -v "$PY" >/dev/null 2>&1; then
    echo "setup: $PY not found; install python3 (with venv) first" >&2
    exit 1
fi
if [ ! -x "$VENV/bin/python" ]; then
    echo "setup: creating $VENV"
    "$PY" -m venv "$VENV" || { echo "setup: '$PY -m venv' failed (Debian: apt-get install python3-venv)" >&2; exit 1; }
fi
VPY="$VENV/bin/python"
"$VPY" -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true

have() { "$VPY" -c "import $1" >/dev/null 2>&1; }

# LAMMPS: the wheel's `lmp` links libmpi.so.12, which the `mpich` wheel provides.
lmp_works() {
    [ -x "$VENV/bin/lmp" ] && echo "info" | "$VENV/bin/lmp" -log none -screen none >/dev/null 2>&1
}
if lmp_works; then
    echo "setup: lammps already installed"
else
    echo "setup: installing lammps + mpich (PyPI wheels)"
    "$VPY" -m pip install --quiet "lammps" "mpich"
    lmp_works || { echo "setup: $VENV/bin/lmp does not run" >&2; exit 1; }
fi
for pkg in pyscf spglib; do
    if have "$pkg"; then
        echo "setup: $pkg already installed"
    else
        echo "setup: installing $pkg"
        "$VPY" -m pip install --quiet "$pkg"
    fi
done
echo "setup: done ($VENV)"

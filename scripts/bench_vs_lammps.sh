#!/usr/bin/env bash
# Like-for-like speed comparison of `matpipe dem bench` with LAMMPS `bond_style bpm/rotational`.
#
#   scripts/bench_vs_lammps.sh [ASSEMBLY_DIR] [STEPS] [THREADS]
#
# ASSEMBLY_DIR (default ../shared/data/dem/bench30k) holds spheres.txt.gz, bonds.txt.gz and
# bench_params.json. matpipe runs the assembly and writes it as a LAMMPS data file (with the
# bond list); LAMMPS (PyPI wheel in .venv, installed by scripts/setup.sh; VENV=... to use
# another) runs the same assembly, bonds and load case for the same number of steps, on
# THREADS MPI ranks when mpirun is available. Prints both step times and their ratio.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=${1:-../shared/data/dem/bench30k}
STEPS=${2:-1000}
THREADS=${3:-1}
VENV=${VENV:-.venv}
VENV=$(cd "$VENV" 2>/dev/null && pwd || echo "$VENV")   # absolute: LAMMPS runs in a temp dir
if [ ! -x "$VENV/bin/lmp" ] && ! "$VENV/bin/python" -c "import lammps" >/dev/null 2>&1; then
    echo "bench_vs_lammps: LAMMPS not found in $VENV; running scripts/setup.sh"
    scripts/setup.sh
fi
cargo build --release --quiet
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
./target/release/matpipe dem bench --assembly "$DIR" --steps "$STEPS" --threads "$THREADS" \
    --lammps-data "$WORK/assembly.data" --json > "$WORK/matpipe.json"
ours_ms=$(python3 -c "import json;print(json.load(open('$WORK/matpipe.json'))['ms_per_step'])")

# The load case, from bench_params.json (data-file atom ids = original ids + 1).
python3 - "$DIR" "$WORK" "$STEPS" <<'PY'
import json, sys, math
d, work, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
p = json.load(open(f"{d}/bench_params.json"))
def ids(key):
    return " ".join(str(k + 1) for k in p[key])
R = p["R"]; E = p["E"]
kr = E * math.pi * R / 2.0          # kn·A with kn = E/(2R), A = πR²
ks = p["kskn"] * kr
kt = ks * R * R / 2.0                # ks·J, J = πR⁴/2
kb = kr * R * R / 4.0                # kn·I, I = πR⁴/4
big = 1e30
open(f"{work}/in.bench", "w").write(f"""
units si
dimension 3
boundary s s s
atom_style bpm/sphere
special_bonds lj 0.0 1.0 1.0 coul 1.0 1.0 1.0
newton on off
comm_modify vel yes cutoff {6 * R}
read_data {work}/assembly.data
bond_style bpm/rotational
bond_coeff 1 {kr} {ks} {kt} {kb} {big} {big} {big} {big} 0.0 0.0 0.0 0.0
pair_style zero {3 * R}
pair_coeff * *
neighbor {R} bin
group bottom id {ids('bottom')}
group top id {ids('top')}
velocity top set 0.0 0.0 {p['v_top']}
fix fb bottom setforce 0.0 0.0 0.0
fix ft top setforce 0.0 0.0 0.0
fix integ all nve/bpm/sphere
timestep {p['dt']}
thermo {steps}
run 10
run {steps}
""")
PY
LMP="$VENV/bin/lmp"
if [ "$THREADS" -gt 1 ] && [ -x "$VENV/bin/mpirun" ]; then
    LMP="$VENV/bin/mpirun -np $THREADS $VENV/bin/lmp"
fi
( cd "$WORK" && $LMP -in in.bench -log log.lammps -screen none )
lmp_s=$(grep "^Loop time" "$WORK/log.lammps" | tail -1 | awk '{print $4}')
lmp_ms=$(python3 -c "print($lmp_s * 1e3 / $STEPS)")
python3 - "$ours_ms" "$lmp_ms" "$THREADS" "$STEPS" <<'PY'
import sys
ours, lmp, t, s = map(float, sys.argv[1:])
print(f"bench30k-style case, {int(s)} steps, {int(t)} thread(s)/rank(s)")
print(f"  matpipe dem bench : {ours:8.3f} ms/step")
print(f"  LAMMPS bpm/rotat. : {lmp:8.3f} ms/step")
print(f"  ratio LAMMPS/matpipe = {lmp/ours:.2f}")
PY

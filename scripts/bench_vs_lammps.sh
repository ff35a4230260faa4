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
#
#   scripts/bench_vs_lammps.sh --physics [ASSEMBLY_DIR] [STEPS]
#
# Physics mode (default bench30k, 2000 steps): the same load case in both engines with no
# damping at all (matpipe: local damping 0, viscous 0; LAMMPS: no damping fix, bond damping
# γ_n = γ_s = γ_r = γ_t = 0, `smooth no`, `break no`), the same time step (the smaller of the
# assembly's own and matpipe's safety·Δt_crit; LAMMPS has no limit of its own), each bond
# with its own stiffnesses on both sides (matpipe writes one LAMMPS bond type per bond with
# Kr = kₙA, Ks = kₛA, Kt = kₛJ, Kb = kₙI, kₙ = E/(Rᵢ + Rⱼ), A, I, J of R̄ = min(Rᵢ, Rⱼ); the
# script re-derives them from the data file and checks), and the same grips: bottom fixed,
# top moving at v_top along z, both with their rotation held (LAMMPS: `fix setforce` on each
# grip plus `fix freeze` on both, which zeroes the torque; matpipe's grips prescribe ω = 0).
# Every 20 steps each engine records the axial reaction force on the top grip, the net force
# of the bonds on its elements (matpipe `dem bench --physics-out`; LAMMPS f_ft[3], the force
# `fix setforce` removes from the group), both negative in tension and labelled with the
# step of the positions they were computed from. The last line is the largest difference
# over the run relative to the largest |force| of LAMMPS's run,
#   max_s |F_matpipe(s) − F_LAMMPS(s)| / max_s |F_LAMMPS(s)|.
# On bench30k over 2000 steps (Δt = 1.5547 µs, matpipe's limit) it is 2.9e-4 (1.2e-5 at the
# last step). With LAMMPS's grips free to rotate it was 1.2 %, with the speed mode's single
# mean-radius bond type 14 %. What remains is the laws' own difference: matpipe's shear is
# incremental at the contact point Rᵢ + g/2 from i (rotated with the bond), LAMMPS's total,
# from the turn of the bond in each particle's frame (quaternions) with the midpoint as arm.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--physics" ]; then
    DIR=${2:-../shared/data/dem/bench30k}
    STEPS=${3:-2000}
    EVERY=${EVERY:-20}
    VENV=${VENV:-.venv}
    VENV=$(cd "$VENV" 2>/dev/null && pwd || echo "$VENV")
    if [ ! -x "$VENV/bin/lmp" ]; then
        echo "bench_vs_lammps: LAMMPS not found in $VENV; running scripts/setup.sh"
        scripts/setup.sh
    fi
    cargo build --release --quiet
    WORK=$(mktemp -d)
    trap 'rm -rf "$WORK"' EXIT
    ./target/release/matpipe dem bench --assembly "$DIR" --steps "$STEPS" --threads 0 --no-damping \
        --physics-out "$WORK/grip_matpipe.csv" --record-every "$EVERY" \
        --lammps-physics-data "$WORK/assembly.data" --json > "$WORK/matpipe.json"
    python3 - "$DIR" "$WORK" "$STEPS" "$EVERY" <<'PY'
import json, sys, math
d, work, steps, every = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
p = json.load(open(f"{d}/bench_params.json"))
m = json.load(open(f"{work}/matpipe.json"))
R = p["R"]
# The bond coefficients matpipe wrote must be the law's, bond by bond.
coeffs = {}
for line in open(f"{work}/assembly.data.coeffs"):
    t = line.split()
    coeffs[int(t[1])] = [float(x) for x in t[2:]]
radius, bonds, sec = {}, [], None
for line in open(f"{work}/assembly.data"):
    t = line.split()
    if not t:
        continue
    if t[0] in ("Atoms", "Bonds"):
        sec = t[0]
        continue
    if sec == "Atoms":
        radius[int(t[0])] = 0.5 * float(t[3])
    elif sec == "Bonds":
        bonds.append((int(t[1]), int(t[2]), int(t[3])))
worst = 0.0
for typ, a, b in bonds:
    ri, rj = radius[a], radius[b]
    rb = p.get("alpha", 1.0) * min(ri, rj)
    kn = p["E"] / (ri + rj)
    ks = p["kskn"] * kn
    area, inert = math.pi * rb * rb, math.pi * rb ** 4 / 4.0
    want = [kn * area, ks * area, ks * 2.0 * inert, kn * inert]
    c = coeffs[typ]
    worst = max(worst, max(abs(c[k] - want[k]) / want[k] for k in range(4)))
    assert c[4:8] == [1e30] * 4 and c[8:12] == [0.0] * 4, f"bond type {typ}: {c}"
assert worst < 1e-12, f"bond coefficients differ from kn·A, ks·A, ks·J, kn·I by {worst:.3e}"
print(f"bond coefficients: {len(bonds)} bonds, one type each, equal to matpipe's law "
      f"(largest relative difference {worst:.1e}); dt = {m['dt_s']:.6e} s "
      f"(assembly {p['dt']:.6e} s, matpipe safety·crit {m['dt_safety'] * m['dt_critical_s']:.6e} s)")
def ids(key):
    return " ".join(str(k + 1) for k in p[key])
open(f"{work}/in.physics", "w").write(f"""
units si
dimension 3
boundary s s s
atom_style bpm/sphere
special_bonds lj 0.0 1.0 1.0 coul 1.0 1.0 1.0
newton on off
comm_modify vel yes cutoff {6 * R}
read_data {work}/assembly.data
bond_style bpm/rotational break no smooth no
include {work}/assembly.data.coeffs
pair_style zero {3 * R}
pair_coeff * *
neighbor {R} bin
group bottom id {ids('bottom')}
group top id {ids('top')}
group grips union bottom top
velocity top set 0.0 0.0 {p['v_top']!r}
fix ft top setforce 0.0 0.0 0.0
fix fb bottom setforce 0.0 0.0 0.0
fix fr grips freeze
fix integ all nve/bpm/sphere
timestep {m['dt_s']!r}
thermo_style custom step f_ft[3]
thermo_modify format float %.17g norm no
thermo {every}
run {steps}
""")
PY
    ( cd "$WORK" && "$VENV/bin/lmp" -in in.physics -log log.lammps -screen none ) || {
        echo "bench_vs_lammps: LAMMPS failed; the end of its log:" >&2
        tail -20 "$WORK/log.lammps" >&2
        exit 1
    }
    python3 - "$WORK" <<'PY'
import csv, sys
work = sys.argv[1]
ours = {int(r["step"]): float(r["grip_force_z_N"]) for r in csv.DictReader(open(f"{work}/grip_matpipe.csv"))}
lmp, on = {}, False
for line in open(f"{work}/log.lammps"):
    t = line.split()
    if t[:2] == ["Step", "f_ft[3]"]:
        on = True
    elif on and len(t) == 2 and t[0].isdigit():
        lmp[int(t[0])] = float(t[1])
    elif on:
        on = False
steps = sorted(set(ours) & set(lmp))
if len(steps) < 2:
    sys.exit(f"bench_vs_lammps: too few common records (matpipe {len(ours)}, LAMMPS {len(lmp)})")
fmax = max(abs(lmp[s]) for s in steps)
diff = {s: abs(ours[s] - lmp[s]) for s in steps}
worst = max(steps, key=lambda s: diff[s])
last = steps[-1]
print(f"{len(steps)} records (steps {steps[0]}..{last}); largest |F_z| (LAMMPS) {fmax:.6e} N")
print(f"{'step':>6} {'matpipe F_z (N)':>18} {'LAMMPS F_z (N)':>18} {'rel. to max':>12}")
show = sorted(set(steps[:: max(1, len(steps) // 10)] + [worst, last]))
for s in show:
    print(f"{s:>6} {ours[s]:>18.8e} {lmp[s]:>18.8e} {diff[s] / fmax:>12.3e}")
print(f"at the last step {last}: matpipe {ours[last]:.8e} N, LAMMPS {lmp[last]:.8e} N "
      f"(pointwise {abs(ours[last] - lmp[last]) / abs(lmp[last]):.3e}); worst at step {worst}")
print(f"max relative difference of the grip force: {diff[worst] / fmax:.6e}")
PY
    exit 0
fi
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

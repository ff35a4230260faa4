#!/usr/bin/env python3
"""The seed's plasticity studies (§2.2.6–2.2.7) with `matpipe dem tensile`.

Each study is a set of runs of one preset with some parameters changed; every run's
summary (E, ν, yield, UTS, strain to failure, breaks by mode, wall time) goes into one
table per study, in `reports/plasticity_studies/studies.md` and `.csv`, and its curve
into `reports/plasticity_studies/<study>/<run>/curve.csv`.

    scripts/plasticity_studies.py [--elements N] [--inertial I] [--only STUDY ...]

Defaults: 2,000-element specimens at the inertial number 1e-3 (minutes on 2 cores);
the seed's sizes are `--elements 15512 --inertial 1e-4` (hours).
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "matpipe")

# study -> (caption, [(run name, preset, [--set ...], extra args)])
STUDIES = {
    "failure_modes": (
        "Failure modes (Figure 60): Table 11 bonds, tension only (shear strong), mixed (σ_c ≈ τ_c), shear only (normal strong)",
        [
            ("tension only", "table11", ["beta_s=10.0"], []),
            ("mixed", "table11", ["beta_n=0.0038", "beta_s=0.019"], []),
            ("shear only", "table11", ["beta_n=1e25"], []),
        ],
    ),
    "hardening": (
        "Hardening (Figures 64, 76): Table 11 bonds, shear-only failure, C₂ = 0.05",
        [
            ("none", "table11", ["beta_n=1e25"], []),
            ("local", "table11", ["beta_n=1e25", 'hardening={kind="local",c2=0.05}'], []),
            ("nearest neighbour", "table11", ["beta_n=1e25", 'hardening={kind="neighbour",c2=0.05}'], []),
            ("non-local α = 2", "table11", ["beta_n=1e25", 'hardening={kind="non_local",c1=0.5,c2=0.05,alpha=2.0}'], []),
            ("non-local α = 20", "table11", ["beta_n=1e25", 'hardening={kind="non_local",c1=0.5,c2=0.05,alpha=20.0}'], []),
        ],
    ),
    "force_restoration": (
        "Force restoration on shear re-formation (Figure 73): Table 11 bonds, shear-only failure",
        [
            ("none", "table11", ["beta_n=1e25"], []),
            ("10 %", "table11", ["beta_n=1e25", "restore=0.1"], []),
            ("full", "table11", ["beta_n=1e25", "restore=1.0"], []),
        ],
    ),
    "gap_and_normal_strength": (
        "Gap parameter and normal strength without the pair potential (Figure 86): Table 13 bonds",
        [
            ("g = 0.25 d̄, βₙ = 10²⁵", "table13", ["pair=none", "g_max_rel=0.25"], []),
            ("g = 0.5 d̄, βₙ = 10²⁵", "table13", ["pair=none", "g_max_rel=0.5"], []),
            ("g = d̄, βₙ = 10²⁵", "table13", ["pair=none"], []),
            ("g = d̄, σ_c = 5τ_c", "table13", ["pair=none", "beta_n=1.2032e-3"], []),
        ],
    ),
    "pair_potential": (
        "Pair-potential strength and cut-off (Table 15, Figures 89–90): Table 13 bonds, g = 0.5 d̄",
        [
            ("no potential", "table13", ["pair=none", "g_max_rel=0.5"], []),
            ("ε/10, R_c = 1.48 d̄", "table13", ["g_max_rel=0.5", "pair={epsilon_J=9.3176e3,sigma_rel=0.923077,r_cut_rel=1.48}"], []),
            ("ε, R_c = 1.1 d̄", "table13", ["g_max_rel=0.5", "pair={epsilon_J=9.3176e4,sigma_rel=0.923077,r_cut_rel=1.1}"], []),
            ("ε, R_c = 1.48 d̄", "table13", ["g_max_rel=0.5"], []),
            ("ε, R_c = 2.5 d̄", "table13", ["g_max_rel=0.5", "pair={epsilon_J=9.3176e4,sigma_rel=0.923077,r_cut_rel=2.5}"], []),
            ("10 ε, R_c = 1.48 d̄", "table13", ["g_max_rel=0.5", "pair={epsilon_J=9.3176e5,sigma_rel=0.923077,r_cut_rel=1.48}"], []),
        ],
    ),
    "size": (
        "Assembly size (Table 16): Table 13 model",
        [(f"{n} elements", "table13", [], ["--elements", str(n)]) for n in (806, 2000, 4394)],
    ),
    "seeds": (
        "Random packings (Table 17): Table 13 model",
        [(f"seed {s}", "table13", [], ["--seed", str(s)]) for s in (1, 2, 3, 4)],
    ),
}

COLUMNS = [
    ("E (GPa)", "E_GPa", 1.0),
    ("ν", "nu", 1.0),
    ("ν_xx", "nu_xx", 1.0),
    ("ν_yy", "nu_yy", 1.0),
    ("0.2 % yield (MPa)", "yield_0p2_MPa", 1.0),
    ("UTS (MPa)", "uts_MPa", 1.0),
    ("failure strain (%)", "failure_strain", 100.0),
    ("tension breaks", "breaks_tension", 1.0),
    ("shear breaks", "breaks_shear", 1.0),
    ("removed", "removed", 1.0),
    ("α", "alpha", 1.0),
    ("F_p/F_b at yield", "pair_to_bond_force", 1.0),
    ("elements", "elements", 1.0),
    ("wall (s)", "wall_s", 1.0),
]


def fmt(v, k):
    if v is None:
        return "—"
    if isinstance(v, (int,)) and k == 1.0:
        return str(v)
    x = v * k
    return f"{x:.4g}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elements", type=int, default=2000)
    ap.add_argument("--inertial", type=float, default=1e-3)
    ap.add_argument("--only", nargs="*", choices=sorted(STUDIES), default=None)
    ap.add_argument("--out", default=os.path.join(ROOT, "reports", "plasticity_studies"))
    a = ap.parse_args()
    if not os.path.exists(BIN):
        sys.exit(f"{BIN} not found: run `cargo build --release` first")
    os.makedirs(a.out, exist_ok=True)
    md = [f"# Plasticity studies ({a.elements} elements unless stated, inertial number {a.inertial:g})", ""]
    rows_csv = []
    for study in a.only or list(STUDIES):
        caption, runs = STUDIES[study]
        md += [f"## {caption}", "", "| run | " + " | ".join(c[0] for c in COLUMNS) + " |", "|---" * (len(COLUMNS) + 1) + "|"]
        for name, preset, sets, extra in runs:
            d = os.path.join(a.out, study, name.replace(" ", "_").replace("/", "_"))
            cmd = [BIN, "dem", "tensile", "--preset", preset, "--inertial", str(a.inertial), "--json", "--out", d]
            if "--elements" not in extra:
                cmd += ["--elements", str(a.elements)]
            for s in ["spheres=40", "sphere_elements=40"] + sets:
                cmd += ["--set", s]
            cmd += extra
            t0 = time.time()
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode != 0:
                md.append(f"| {name} | failed: {p.stderr.strip().splitlines()[-1] if p.stderr.strip() else p.returncode} |")
                print(f"{study}/{name}: FAILED\n{p.stderr}", file=sys.stderr)
                continue
            s = json.loads(p.stdout)
            md.append(f"| {name} | " + " | ".join(fmt(s.get(k), m) for _, k, m in COLUMNS) + " |")
            rows_csv.append({"study": study, "run": name, **{k: s.get(k) for _, k, _ in COLUMNS}})
            print(f"{study}/{name}: {time.time() - t0:.1f} s", file=sys.stderr)
        md.append("")
        ref = {"size": "table16_dem_size.csv", "seeds": "table17_dem_seeds.csv", "failure_modes": None}.get(study)
        if ref:
            with open(os.path.join(ROOT, "data", "tensile", ref)) as f:
                rows = list(csv.reader(f))
            md += [f"The seed's values (`data/tensile/{ref}`):", "", "| " + " | ".join(rows[0]) + " |", "|---" * len(rows[0]) + "|"]
            md += ["| " + " | ".join(r) + " |" for r in rows[1:]]
            md.append("")
    with open(os.path.join(ROOT, "data", "tensile", "table14_dem_validation.csv")) as f:
        rows = list(csv.reader(f))
    md += ["The seed's Table 14 (`data/tensile/table14_dem_validation.csv`):", "", "| " + " | ".join(rows[0]) + " |", "|---" * len(rows[0]) + "|"]
    md += ["| " + " | ".join(r) + " |" for r in rows[1:]] + [""]
    with open(os.path.join(a.out, "studies.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    with open(os.path.join(a.out, "studies.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["study", "run"] + [k for _, k, _ in COLUMNS])
        w.writeheader()
        w.writerows(rows_csv)
    print(os.path.join(a.out, "studies.md"))


if __name__ == "__main__":
    main()

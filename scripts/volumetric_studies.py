#!/usr/bin/env python3
"""Studies of the volumetric many-body term with matpipe's own commands.

1. `crystals`: every crystal of data/calibrate/cubic_crystals.csv with C12 > C44
   calibrated with `matpipe calibrate crystal` (imposed bonds + the term): reached
   constants, block standard errors, distance in (C12/C11, C44/C11), runs, wall time.
2. `poisson`: isotropic networks at requested Poisson's ratios with
   `matpipe dem isotropic --nu`: ν reached, its block error, E, the deviatoric
   constant against its mean-field value.

Tables go to reports/volumetric_studies/<study>.csv and studies.md.

    scripts/volumetric_studies.py [--elements N] [--only crystals|poisson]

Defaults: 1,000-element assemblies (about 40 s per crystal, 10 s per ν on 2 cores).
"""

import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "matpipe")
OUT = os.path.join(ROOT, "reports", "volumetric_studies")


def run(args):
    p = subprocess.run([BIN] + args + ["--json"], capture_output=True, text=True)
    if p.returncode not in (0, 2):
        return None, p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
    return json.loads(p.stdout), None


def crystals(n):
    rows = []
    with open(os.path.join(ROOT, "data", "calibrate", "cubic_crystals.csv")) as f:
        for r in csv.DictReader(f):
            c11, c12, c44 = float(r["C11_GPa"]), float(r["C12_GPa"]), float(r["C44_GPa"])
            if c12 <= c44:
                continue
            d, err = run(["calibrate", "crystal", "--C11", str(c11), "--C12", str(c12), "--C44", str(c44), "--elements", str(n)])
            row = {"material": r["material"], "target_C11_GPa": c11, "target_C12_GPa": c12, "target_C44_GPa": c44, "zener": 2 * c44 / (c11 - c12)}
            if d is None:
                row.update({"error": err})
            else:
                p = d["params"]
                row.update({
                    "C11_GPa": d["C11_GPa"], "C12_GPa": d["C12_GPa"], "C44_GPa": d["C44_GPa"],
                    "se_C12_GPa": d["se_GPa"]["C12"], "se_C44_GPa": d["se_GPa"]["C44"],
                    "distance": d["distance"], "C11_error": d["C11_error"], "reached": d["reached"],
                    "deviatoric": p["deviatoric"], "volumetric": p["volumetric"],
                    "C12*/C11*": p["C12_star_over_C11_star"], "C44*/C11*": p["C44_star_over_C11_star"],
                    "runs": len(d["runs"]), "wall_s": d["wall_s"],
                })
            print(json.dumps(row), file=sys.stderr)
            rows.append(row)
    return "Crystals with C12 > C44 (imposed bonds + volumetric term, six-path confirmation)", rows


def poisson(n):
    rows = []
    for nu in [0.15, 0.20, 0.25, 0.30, 0.35, 0.40]:
        d, err = run(["dem", "isotropic", "--nu", str(nu), "--elements", str(n)])
        row = {"nu_target": nu}
        if d is None:
            row["error"] = err
        else:
            row.update({"nu": d["nu"], "nu_se": d["nu_se"], "E_GPa": d["E_GPa"], "deviatoric": d["params"]["deviatoric"],
                        "analytic_deviatoric": d["analytic_deviatoric"], "runs": len(d["runs"]), "reached": d["reached"], "wall_s": d["wall_s"]})
        print(json.dumps(row), file=sys.stderr)
        rows.append(row)
    return "Isotropic networks (kₛ/kₙ = 0.2) at requested Poisson's ratios, E = 198 GPa", rows


def fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elements", type=int, default=1000)
    ap.add_argument("--only", choices=["crystals", "poisson"], action="append")
    a = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    md = []
    for name, f in [("crystals", crystals), ("poisson", poisson)]:
        if a.only and name not in a.only:
            continue
        cap, rows = f(a.elements)
        keys = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        with open(os.path.join(OUT, f"{name}.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
        md.append(f"## {cap} ({a.elements} elements)\n")
        md.append("| " + " | ".join(keys) + " |")
        md.append("|" + "---|" * len(keys))
        for r in rows:
            md.append("| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |")
        md.append("")
    with open(os.path.join(OUT, "studies.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")


if __name__ == "__main__":
    main()

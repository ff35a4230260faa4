#!/usr/bin/env python3
"""Periodic DFT energies of strained one-atom FCC cells with PySCF (matpipe xcheck).

Reads a JSON job from the file named by the first argument:
  {"element": "Ni", "a_angstrom": 3.52, "kmesh": [2,2,2], "basis": "gth-szv-molopt-sr",
   "pseudo": "gth-pbe", "xc": "pbe", "ke_cutoff_hartree": 60.0 (or null: PySCF default),
   "smearing_hartree": 0.005, "spin_polarised": true, "initial_moment": 0.6,
   "states": [{"id": 0, "F": [[1,0,0],[0,1,0],[0,0,1]]}, ...]}
Each state's lattice is F applied to the primitive FCC vectors (a/2)(0,1,1), (1,0,1), (1,1,0).
Writes one JSON line per state to stdout as it finishes:
  {"id": 0, "energy_hartree": ..., "e_tot_hartree": ..., "e_zero_hartree": ...,
   "volume_bohr3": ..., "converged": true, "wall_s": ..., "moment_bohr_magneton": ...}
energy_hartree is the Mermin free energy F = E - sigma*S that the smeared SCF minimises
(variational, so smooth in the strain); e_tot is E(T) and e_zero the sigma -> 0 estimate
E - sigma*S/2.
and progress to stderr. Units: Hartree, Bohr (PySCF atomic units) on output.
"""
import json
import sys
import time
import warnings

import numpy as np
from pyscf.pbc import dft, gto, scf

ANGSTROM_TO_BOHR = 1.0 / 0.52917721092


def main():
    job = json.load(open(sys.argv[1]))
    a = float(job["a_angstrom"])
    prim = 0.5 * a * np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    dm_prev = None
    mesh = job.get("mesh")
    for st in job["states"]:
        t0 = time.time()
        F = np.array(st["F"], dtype=float)
        cell = gto.Cell()
        cell.a = prim @ F.T  # rows are lattice vectors: a_i' = F a_i
        cell.atom = [[job["element"], (0.0, 0.0, 0.0)]]
        cell.basis = job["basis"]
        cell.pseudo = job["pseudo"]
        if job.get("ke_cutoff_hartree"):
            cell.ke_cutoff = float(job["ke_cutoff_hartree"])
        if mesh is not None:
            # The same FFT mesh for every strain: a mesh that jumps with the cell would
            # put steps into E(strain) far larger than the elastic energy.
            cell.mesh = mesh
        cell.verbose = 0
        polar = bool(job.get("spin_polarised"))
        cell.spin = 0
        with warnings.catch_warnings():
            # An odd electron count with spin 0 is fine here: smearing sets the occupations.
            warnings.simplefilter("ignore")
            cell.build()
        if mesh is None:
            mesh = [int(m) for m in cell.mesh]
        nelec = cell.nelectron
        kmesh = job["kmesh"]
        gamma = list(kmesh) == [1, 1, 1]
        # Γ-point UKS needs Nα − Nβ of the parity of N; with k-points PySCF checks the
        # parity over the k-point supercell (N·N_k). Smearing with fix_spin=False then
        # lets the moment float.
        if polar and gamma and nelec % 2 == 1:
            cell.spin = 1
            cell.build()
        if gamma:
            mf = dft.UKS(cell) if polar else dft.RKS(cell)
        else:
            kpts = cell.make_kpts(kmesh)
            mf = dft.KUKS(cell, kpts) if polar else dft.KRKS(cell, kpts)
        mf.xc = job["xc"]
        mf.conv_tol = 1e-9
        mf.max_cycle = 100
        mf = scf.addons.smearing_(mf, sigma=float(job["smearing_hartree"]), method="fermi", fix_spin=False) \
            if polar else scf.addons.smearing_(mf, sigma=float(job["smearing_hartree"]), method="fermi")
        if dm_prev is None:
            dm0 = mf.get_init_guess()
            if polar:
                m = float(job.get("initial_moment", 0.6))
                dm0 = np.asarray(dm0)
                na = dm0[0] * (1.0 + m / nelec)
                nb = dm0[1] * (1.0 - m / nelec)
                dm0 = np.array([na, nb])
        else:
            dm0 = dm_prev
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            e = mf.kernel(dm0)
        dm_prev = mf.make_rdm1()
        moment = 0.0
        if polar:
            try:
                occ = mf.mo_occ
                if gamma:
                    moment = float(np.sum(occ[0]) - np.sum(occ[1]))
                else:
                    nk = len(occ[0])
                    moment = float((sum(np.sum(o) for o in occ[0]) - sum(np.sum(o) for o in occ[1])) / nk)
            except Exception:
                moment = float("nan")
        e_free = getattr(mf, "e_free", None)
        e_zero = getattr(mf, "e_zero", None)
        out = {
            "id": st["id"],
            "energy_hartree": float(e_free if e_free is not None else e),
            "e_tot_hartree": float(e),
            "e_zero_hartree": float(e_zero if e_zero is not None else e),
            "volume_bohr3": float(abs(np.linalg.det(cell.a)) * ANGSTROM_TO_BOHR ** 3),
            "converged": bool(mf.converged),
            "wall_s": time.time() - t0,
            "moment_bohr_magneton": moment,
            "nao": int(cell.nao),
            "mesh": [int(m) for m in cell.mesh],
        }
        print(json.dumps(out), flush=True)
        print(f"state {st['id']} F = {out['energy_hartree']:.10f} Ha ({out['wall_s']:.1f} s)", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()

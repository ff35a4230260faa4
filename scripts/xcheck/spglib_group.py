#!/usr/bin/env python3
"""Space-group number of cells with spglib (used by matpipe's symmetry tests).

stdin: JSON list of {"lattice": 3x3 rows (Å), "positions": fractional, "numbers": Z};
stdout: JSON list of space-group numbers.
"""
import json
import sys

import spglib

cells = json.load(sys.stdin)
out = []
for c in cells:
    ds = spglib.get_symmetry_dataset((c["lattice"], c["positions"], c["numbers"]), symprec=c.get("symprec", 1e-3))
    out.append(int(ds.number if hasattr(ds, "number") else ds["number"]))
print(json.dumps(out))

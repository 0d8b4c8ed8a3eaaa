# Run by Blender's Python (it ships NumPy): ... --python compare_npy.py -- A.npy B.npy TOLERANCE
# Exit 0 when both arrays have one shape and differ by at most TOLERANCE everywhere.
import sys

import numpy as np

a_path, b_path, tol = sys.argv[sys.argv.index("--") + 1:]
a, b = np.load(a_path), np.load(b_path)
if a.shape != b.shape:
    print(f"FAIL: shapes differ: {a_path} {a.shape}, {b_path} {b.shape}")
    sys.exit(1)
worst = float(np.abs(a - b).max())
print(f"{a_path} vs {b_path}: shape {a.shape}, max difference {worst:.3g} (tolerance {tol})")
sys.exit(0 if worst <= float(tol) else 1)

"""Regenerates the artlib reference files used by tests/it/artlib.rs.

Run with artlib 0.1.12 installed (pip install artlib==0.1.12); not needed by the tests themselves.
Each case: case_<k>.data.csv (rows in [0,1]), case_<k>.labels.txt (one label per line, from
artlib's compiled FuzzyART, data bounds pinned to [0,1]), case_<k>.weights.csv (one category per
row, 2d columns, Python repr = shortest round-trip decimal).
"""
import sys
import numpy as np
from artlib.optimized.backends.cpp.FuzzyART import FuzzyART

# (rho, alpha, beta, d, n, seed)
CASES = [
    (0.9, 0.001, 1.0, 5, 1500, 1),
    (0.75, 0.001, 1.0, 2, 1500, 2),
    (0.5, 0.01, 0.5, 5, 1000, 3),
    (0.95, 0.001, 0.1, 3, 1000, 4),
    (0.9, 0.001, 1.0, 5, 3000, 5),
    (0.625, 0.0001, 0.25, 4, 1000, 6),
]


def data(rng, n, d):
    rows = []
    for _ in range(n):
        kind = rng.integers(0, 3)
        if kind == 0:
            rows.append(rng.random(d))
        elif kind == 1:
            rows.append(rng.integers(0, 9, d) / 8.0)
        else:
            rows.append(np.minimum(0.3 + 0.1 * rng.random(d), 1.0))
    return np.array(rows, dtype=np.float64)


def main(out):
    for k, (rho, alpha, beta, d, n, seed) in enumerate(CASES):
        X = data(np.random.default_rng(seed), n, d)
        m = FuzzyART(rho=rho, alpha=alpha, beta=beta)
        m.set_data_bounds(np.zeros(d), np.ones(d))
        m.fit(m.prepare_data(X))
        with open(f"{out}/case_{k}.data.csv", "w") as f:
            for r in X:
                f.write(",".join(repr(float(v)) for v in r) + "\n")
        with open(f"{out}/case_{k}.labels.txt", "w") as f:
            for l in m.labels_:
                f.write(f"{int(l)}\n")
        with open(f"{out}/case_{k}.weights.csv", "w") as f:
            for w in m.W:
                f.write(",".join(repr(float(v)) for v in w) + "\n")
        print(k, rho, alpha, beta, d, n, "categories:", len(m.W))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")

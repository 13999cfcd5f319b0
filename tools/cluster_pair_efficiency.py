"""How many of the lanes a cluster-pair pass (4 i x 4 j particles per vector step) would compute
are pairs within the kernel support: a lattice of unit spacing sorted into the engine's cells
(support x (1 + skin), x fastest), clusters of up to 4 consecutive particles of one cell, and
every cluster pair whose bounding boxes come within the cells' reach counted in full.
Run: `python tools/cluster_pair_efficiency.py` (README, "Session 20")."""
import numpy as np
from scipy.spatial import cKDTree
def est(dim: int, n: int, support: float = 2.83, skin: float = 0.1, c: int = 4) -> None:
    g = np.stack(np.meshgrid(*[np.arange(n)] * dim, indexing="ij"), -1).reshape(-1, dim)[:, ::-1].astype(float)  # x fastest
    cell = support * (1 + skin)
    ci = np.floor(g / cell).astype(int)
    key = np.zeros(len(g), int)
    for a in reversed(range(dim)):
        key = key * (ci[:, a].max() + 1) + ci[:, a]
    order = np.argsort(key, kind="stable")
    p = g[order]
    # clusters: c consecutive particles within one cell
    k = key[order]
    cl = []
    start = 0
    for s in range(1, len(p) + 1):
        if s == len(p) or k[s] != k[start] or s - start == c:
            cl.append((start, s)); start = s
    lo = np.array([p[a:b].min(0) for a, b in cl]); hi = np.array([p[a:b].max(0) for a, b in cl])
    # cluster pairs whose boxes lie within support (+ skin)
    cen = (lo + hi) / 2; rad = np.linalg.norm(hi - lo, axis=1).max() / 2
    t = cKDTree(cen)
    lanes = 0
    cut = support * (1 + skin)
    for i, nb in enumerate(t.query_ball_point(cen, cut + 2 * rad)):
        for j in nb:
            if j < i: continue
            d = np.maximum(0, np.maximum(lo[j] - hi[i], lo[i] - hi[j]))
            if np.dot(d, d) < cut * cut:
                lanes += (cl[i][1] - cl[i][0]) * (cl[j][1] - cl[j][0])
    pairs = len(cKDTree(p).query_pairs(support))
    print(f"{dim}-D lattice {n}^{dim}: half pairs {pairs}, cluster lanes {lanes}, efficiency {pairs / lanes:.2f}, clusters {len(cl)} (mean size {len(p) / len(cl):.2f})")

if __name__ == "__main__":
    est(2, 120)  # h/dx 1.414 (the matched DualSPHysics case)
    est(3, 30, support=2.6)  # h/dx 1.3 (the 3-D dam break)
    est(3, 30, support=4.0)  # h/dx 2 (the hull)

"""How many of the lanes a cluster-pair pass (4 i x 4 j particles per vector step) would compute
are pairs within the kernel support: a lattice of unit spacing sorted into the engine's cells
(support x (1 + skin), x fastest), clusters of up to 4 consecutive particles of one cell, and
every cluster pair whose bounding boxes come within the cells' reach counted in full.
Run: `python tools/cluster_pair_efficiency.py` (docs/performance.md, "Session 20")."""
import numpy as np
from scipy.spatial import cKDTree


def cell_clusters(points: np.ndarray, cell: float, size: int) -> list[tuple[int, int]]:
    """[begin, end) of runs of up to `size` consecutive points of one cell (points in cell order)."""
    key = cell_keys(points, cell)
    runs, start = [], 0
    for s in range(1, len(points) + 1):
        if s == len(points) or key[s] != key[start] or s - start == size:
            runs.append((start, s))
            start = s
    return runs


def cell_keys(points: np.ndarray, cell: float) -> np.ndarray:
    """Linear cell index, x fastest."""
    ci = np.floor(points / cell).astype(int)
    key = np.zeros(len(points), int)
    for a in reversed(range(points.shape[1])):
        key = key * (ci[:, a].max() + 1) + ci[:, a]
    return key


def efficiency(dim: int, n: int, support: float, skin: float, size: int = 4) -> None:
    """Print the pairs within `support` over the lanes of all cluster pairs within the cells' reach."""
    lattice = np.stack(np.meshgrid(*[np.arange(n)] * dim, indexing="ij"), -1).reshape(-1, dim)[:, ::-1]
    reach = support * (1 + skin)
    p = lattice[np.argsort(cell_keys(lattice.astype(float), reach), kind="stable")].astype(float)
    runs = cell_clusters(p, reach, size)
    lo = np.array([p[a:b].min(0) for a, b in runs])
    hi = np.array([p[a:b].max(0) for a, b in runs])
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo, axis=1).max() / 2
    lanes = 0
    for i, near in enumerate(cKDTree(centre).query_ball_point(centre, reach + 2 * radius)):
        for j in near:
            gap = np.maximum(0, np.maximum(lo[j] - hi[i], lo[i] - hi[j]))
            if j >= i and gap @ gap < reach * reach:
                lanes += (runs[i][1] - runs[i][0]) * (runs[j][1] - runs[j][0])
    pairs = len(cKDTree(p).query_pairs(support))
    print(f"{dim}-D lattice {n}^{dim}, support {support} dx, skin {skin}: half pairs {pairs}, cluster lanes "
          f"{lanes}, efficiency {pairs / lanes:.2f}, clusters {len(runs)} (mean size {len(p) / len(runs):.2f})")


if __name__ == "__main__":
    efficiency(2, 120, 2.83, 0.10)  # h/dx 1.414 (the matched DualSPHysics case), the 2-D skin
    efficiency(3, 30, 2.6, 0.05)    # h/dx 1.3 (the 3-D dam break), the 3-D skin
    efficiency(3, 30, 4.0, 0.05)    # h/dx 2 (the hull)

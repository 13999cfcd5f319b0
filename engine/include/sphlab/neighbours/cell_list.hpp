// Cell-linked list neighbour search, standalone: no physics here.
//
// The cell edge is the kernel support plus an optional skin, divided by SPHLAB_CELLS_PER_SUPPORT
// (R), and a search visits the 2R+1 cells along each axis around the point's cell. With a skin the
// list stays exact while no point has moved more than half the skin since the last sort (see
// Grid::skin), so a caller may re-sort only then. Particles are reordered so that each
// cell's particles are contiguous in memory; cells are numbered with x fastest, so the 2R+1
// cells of a row in x form one contiguous range. Periodic axes wrap with the minimum-image shift;
// they need at least three supports (so at least 2R+1 cells): no neighbour cell is visited twice.
//
// Benchmark build variant SPHLAB_CELL_INDEX_ONLY=1 (python -m sphlab.bench_levers): the particles
// stay in storage order and the cell list holds their indices in cell order; every search goes
// through that index (one indirection per candidate) and the caller does not permute.
#pragma once

#ifndef SPHLAB_CELL_INDEX_ONLY
#define SPHLAB_CELL_INDEX_ONLY 0
#endif
// Cells per kernel support (benchmark lever, python -m sphlab.bench_levers): smaller cells test
// fewer candidates per neighbour ((2R+1)^Dim / R^Dim supports^Dim of candidates) for more ranges.
#ifndef SPHLAB_CELLS_PER_SUPPORT
#define SPHLAB_CELLS_PER_SUPPORT 1
#endif

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sphlab/core/parallel.hpp"
#include "sphlab/core/types.hpp"
#include "sphlab/neighbours/colour_tiles.hpp"

namespace sphlab {

inline constexpr int cells_per_support = SPHLAB_CELLS_PER_SUPPORT;
static_assert(cells_per_support >= 1, "SPHLAB_CELLS_PER_SUPPORT must be a positive integer");

template <int Dim>
struct Grid {
    Vec<Dim> lower = Vec<Dim>::Zero();
    Vec<Dim> upper = Vec<Dim>::Ones();
    Vec<Dim> extent = Vec<Dim>::Ones();
    Vec<Dim> inv_cell_size = Vec<Dim>::Ones();
    std::array<bool, Dim> periodic{};
    std::array<int, Dim> cells{};
    Real support = 1.0;  // the search radius
    Real skin_asked = 0.0;  // the skin make() was asked for (the cells may leave more)

    // skin: how much longer than the support the stencil's reach should be (cells of
    // (support + skin) / R); 0 for cells of the support.
    static Grid make(const Vec<Dim>& lower, const Vec<Dim>& upper, const std::array<bool, Dim>& periodic,
                     Real support, Real skin = 0.0) {
        Grid g;
        g.lower = lower;
        g.upper = upper;
        g.extent = upper - lower;
        g.periodic = periodic;
        g.support = support;
        g.skin_asked = skin;
        if (!(support > 0.0)) throw std::invalid_argument("kernel support must be positive");
        if (!(skin >= 0.0 && std::isfinite(skin))) throw std::invalid_argument("cell skin must be non-negative");
        for (int a = 0; a < Dim; ++a) {
            if (!(g.extent[a] > 0.0))
                throw std::invalid_argument("domain upper bound must exceed lower bound on axis " + std::to_string(a));
            // The cell edge exceeds the support by a relative 1e-9 so that rounding in the cell
            // index can never put two points closer than the support two cells apart.
            constexpr int R = cells_per_support;
            const double n = std::floor(g.extent[a] / ((support + skin) / R * (1.0 + 1e-9)));
            if (n > 1e7) throw std::invalid_argument("domain too large for the kernel support (over 1e7 cells per axis)");
            g.cells[a] = std::max(1, static_cast<int>(n));
            if (periodic[a] && g.cells[a] < 3 * R && g.extent[a] >= 3.0 * support * (1.0 - 1e-12)) g.cells[a] = 3 * R;
            if (periodic[a] && g.cells[a] < 3 * R)
                throw std::invalid_argument("periodic axis " + std::to_string(a) +
                                            " must be at least 3 kernel supports long");
            g.inv_cell_size[a] = g.cells[a] / g.extent[a];
        }
        return g;
    }

    // The skin the searches use: the skin asked for, or less where the cells give less (0 where a
    // periodic axis had to be cut into cells of the support). A search around the cell a point was
    // sorted into finds every neighbour within the support as long as neither has moved by half of
    // it since the sort, and the candidate lists hold the points within the support plus it.
    // The cells' whole count along an axis usually leaves them longer than asked: in a small box
    // by much (a periodic 3-D box of 22 spacings, h = 1.5 dx, gets 6 cells of 1.22 supports for a
    // skin of 0.05), and listing candidates out to what the cells give cost the 1e4-particle 3-D
    // tank 6-25 % more per step in four side-by-side runs (docs/performance.md, "Session 30"), so
    // the extra length serves no search.
    Real skin() const { return std::min(cell_skin(), skin_asked); }

    // The skin the cells give: how much longer than the support the stencil reaches along every
    // axis (R cell edges minus the support; an axis whose stencil spans all its cells from any
    // cell, non-periodic and at most R + 1 cells long, has no limit).
    Real cell_skin() const {
        Real s = std::numeric_limits<Real>::infinity();
        for (int a = 0; a < Dim; ++a)
            if (periodic[a] || cells[a] > cells_per_support + 1)
                s = std::min(s, cells_per_support * extent[a] / cells[a] / (1.0 + 1e-9) - support);
        return std::max<Real>(s, 0.0);
    }

    std::size_t cell_count() const {
        std::size_t n = 1;
        for (int a = 0; a < Dim; ++a) n *= static_cast<std::size_t>(cells[a]);
        return n;
    }

    int coordinate(Real x, int axis) const {
        const int c = static_cast<int>(std::floor((x - lower[axis]) * inv_cell_size[axis]));
        return std::clamp(c, 0, cells[axis] - 1);
    }

    std::size_t linear(const std::array<int, Dim>& c) const {
        std::size_t k = static_cast<std::size_t>(c[Dim - 1]);
        for (int a = Dim - 2; a >= 0; --a) k = k * static_cast<std::size_t>(cells[a]) + static_cast<std::size_t>(c[a]);
        return k;
    }

    std::size_t cell_of(const Vec<Dim>& x) const {
        std::array<int, Dim> c;
        for (int a = 0; a < Dim; ++a) c[a] = coordinate(x[a], a);
        return linear(c);
    }
};

// A number no other sort in this process got (from 1): what was built from one sort's order can
// tell whether it is still current, whichever cell list sorted since.
inline std::uint64_t next_sort_id() {
    static std::atomic<std::uint64_t> last{0};
    return ++last;
}

template <int Dim>
class CellList {
public:
    void configure(const Grid<Dim>& grid) {
        grid_ = grid;
        support2_ = grid.support * grid.support;
        skin_ = grid.skin();
        cell_start_.assign(grid.cell_count() + 1, 0);
        sort_id_ = 0;  // nothing sorted into these cells yet
    }
    const Grid<Dim>& grid() const { return grid_; }
    // (Grid::skin.)
    Real skin() const { return skin_; }

    // Computes order (new index -> old index) that sorts the points by cell, stably, and the
    // cell ranges valid once the points are stored in that order.
    void sort(const std::vector<Vec<Dim>>& points, std::vector<std::uint32_t>& order) {
        const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(points.size());
        sort_id_ = next_sort_id();
        keys_.resize(points.size());
#pragma omp parallel for SPHLAB_PARTICLE_SCHEDULE
        for (std::ptrdiff_t i = 0; i < n; ++i) keys_[i] = static_cast<std::uint32_t>(grid_.cell_of(points[i]));
        std::fill(cell_start_.begin(), cell_start_.end(), 0u);
        for (std::ptrdiff_t i = 0; i < n; ++i) ++cell_start_[keys_[i] + 1];
        for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
        cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
        order.resize(points.size());
#if SPHLAB_CELL_INDEX_ONLY
        for (std::ptrdiff_t i = 0; i < n; ++i) order[cursor_[keys_[i]]++] = static_cast<std::uint32_t>(i);
        index_ = order;
        sorted_cell_.swap(keys_);  // the cell of each stored point, by storage index
#else
        sorted_cell_.resize(points.size());
        for (std::ptrdiff_t i = 0; i < n; ++i) {
            const std::uint32_t slot = cursor_[keys_[i]]++;
            order[slot] = static_cast<std::uint32_t>(i);
            sorted_cell_[slot] = keys_[i];  // the cell of each point as it will be stored
        }
        tiles_.build(grid_.cells, grid_.periodic, cells_per_support, cell_start_);
#endif
    }

    // The half stencil's parallel schedule (colour_tiles.hpp), rebuilt by sort().
    const ColourTiles<Dim>& tiles() const { return tiles_; }
    // Which sort the cells are from (next_sort_id; 0 before the first).
    std::uint64_t sort_id() const { return sort_id_; }
    // The stored points of a cell: [cell_begin(c), cell_begin(c + 1)).
    std::uint32_t cell_begin(std::size_t cell) const { return cell_start_[cell]; }
    // The cell the stored point k was sorted into.
    std::uint32_t cell_of_stored(std::uint32_t k) const { return sorted_cell_[k]; }

    // Whether the caller must store the points in the order of the last sort() (the default).
    static constexpr bool needs_permute = !SPHLAB_CELL_INDEX_ONLY;

    // The storage index of the k-th point in cell order: k itself when the points are stored in
    // cell order (the default).
    std::ptrdiff_t stored(std::ptrdiff_t k) const {
#if SPHLAB_CELL_INDEX_ONLY
        return static_cast<std::ptrdiff_t>(index_[static_cast<std::size_t>(k)]);
#else
        return k;
#endif
    }

    // As above, for the stored point k, searching around the cell it was sorted into (not the
    // cell of its current position): the search stays symmetric between two sorts, so every
    // pair interacts both ways and pairwise forces conserve momentum exactly.
    template <class F>
    void for_each_neighbour_of(std::uint32_t k, const std::vector<Vec<Dim>>& points, F&& f) const {
        const std::array<int, Dim> c = sorted_coordinates(k);
        std::array<int, Dim> cursor = c;
        Vec<Dim> shift = Vec<Dim>::Zero();
        auto leaf = [&](std::uint32_t b, std::uint32_t e, const Vec<Dim>& s) { scan(points[k], points, b, e, s, f); };
        visit_axis<Dim - 1, false>(k, c, cursor, shift, false, leaf);
    }

    // Calls f(j, dx, r2) for every stored point j with |x - x_j|^2 < support^2, where dx is the
    // minimum-image x - x_j. `points` must be the array sorted with the last sort().
    template <class F>
    void for_each_neighbour(const Vec<Dim>& x, const std::vector<Vec<Dim>>& points, F&& f) const {
        std::array<int, Dim> c;
        for (int a = 0; a < Dim; ++a) c[a] = grid_.coordinate(x[a], a);
        std::array<int, Dim> cursor = c;  // the cell being visited; c stays the centre
        Vec<Dim> shift = Vec<Dim>::Zero();
        auto leaf = [&](std::uint32_t b, std::uint32_t e, const Vec<Dim>& s) { scan(x, points, b, e, s, f); };
        visit_axis<Dim - 1, false>(0, c, cursor, shift, false, leaf);
    }

    // Half stencil: calls f(j, dx, r2) for the neighbours j of the stored point k that come
    // "after" it (rows of cells ahead in the slower axes, and in its own row the points stored
    // after k up to R cells ahead in x), so that over all k every unordered pair within the support
    // is visited exactly once (for symmetric, half-pair evaluation).
    template <class F>
    void for_each_forward_neighbour_of(std::uint32_t k, const std::vector<Vec<Dim>>& points, F&& f) const {
        static_assert(sizeof(F) > 0 && !SPHLAB_CELL_INDEX_ONLY, "the half stencil needs the points in cell order");
        const std::array<int, Dim> c = sorted_coordinates(k);
        std::array<int, Dim> cursor = c;
        Vec<Dim> shift = Vec<Dim>::Zero();
        auto leaf = [&](std::uint32_t b, std::uint32_t e, const Vec<Dim>& s) { scan(points[k], points, b, e, s, f); };
        visit_axis<Dim - 1, true>(k, c, cursor, shift, false, leaf);
    }

    // The half stencil of the stored point k as ranges of stored points: calls
    // ranges(begin, end, shift) for each, where shift is the minimum-image shift to add to x_k,
    // in the order for_each_forward_neighbour_of visits them (which scans exactly these ranges).
    template <class G>
    void for_each_forward_range_of(std::uint32_t k, G&& ranges) const {
        static_assert(sizeof(G) > 0 && !SPHLAB_CELL_INDEX_ONLY, "the half stencil needs the points in cell order");
        const std::array<int, Dim> c = sorted_coordinates(k);
        std::array<int, Dim> cursor = c;
        Vec<Dim> shift = Vec<Dim>::Zero();
        visit_axis<Dim - 1, true>(k, c, cursor, shift, false, ranges);
    }

    // The full stencil around the cell of x (clamped into the grid, as for_each_neighbour
    // searches) as ranges of stored points: calls ranges(begin, end, shift), shift the
    // minimum-image shift to add to x, in the order for_each_neighbour scans them.
    template <class G>
    void for_each_range_around(const Vec<Dim>& x, G&& ranges) const {
        std::array<int, Dim> c;
        for (int a = 0; a < Dim; ++a) c[a] = grid_.coordinate(x[a], a);
        std::array<int, Dim> cursor = c;
        Vec<Dim> shift = Vec<Dim>::Zero();
        visit_axis<Dim - 1, false>(0, c, cursor, shift, false, ranges);
    }

    // The squared search radius: a candidate j is a neighbour where |dx|^2 < support_squared().
    Real support_squared() const { return support2_; }

private:
    // The cell coordinates of the cell the stored point k was sorted into.
    std::array<int, Dim> sorted_coordinates(std::uint32_t k) const {
        // (32-bit division, and none for the slowest axis: this runs once per point and search.)
        std::array<int, Dim> c;
        std::uint32_t lin = sorted_cell_[k];
        for (int a = 0; a < Dim - 1; ++a) {
            const std::uint32_t n = static_cast<std::uint32_t>(grid_.cells[a]);
            c[a] = static_cast<int>(lin % n);
            lin /= n;
        }
        c[Dim - 1] = static_cast<int>(lin);
        return c;
    }

    // Recurses over the axes from the slowest down to axis 1; axis 0 is handled as a range. Half:
    // the half stencil of the stored point k (for_each_forward_neighbour_of); `ahead` says that a
    // slower axis already stepped forward, so this axis takes all its offsets. Each range of stored
    // points to scan goes to leaf(begin, end, shift).
    template <int Axis, bool Half, class L>
    void visit_axis(std::uint32_t k, const std::array<int, Dim>& centre, std::array<int, Dim>& c, Vec<Dim>& shift,
                    bool ahead, L& leaf) const {
        if constexpr (Axis == 0) {
            if (!Half || ahead) {
                visit_row(centre, c, shift, leaf);
                return;
            }
            // The own row: the points stored after k in its cell and the R cells ahead in x.
            const int n = grid_.cells[0];
            const int hi = centre[0] + cells_per_support;
            c[0] = std::min(hi, n - 1);
            leaf(k + 1, cell_start_[grid_.linear(c) + 1], shift);
            if (grid_.periodic[0] && hi >= n) {
                shift[0] = -grid_.extent[0];
                c[0] = 0;
                const std::uint32_t begin = cell_start_[grid_.linear(c)];
                c[0] = hi - n;
                leaf(begin, cell_start_[grid_.linear(c) + 1], shift);
                shift[0] = 0.0;
            }
            c[0] = centre[0];
        } else {
            const int n = grid_.cells[Axis];
            for (int o = (Half && !ahead) ? 0 : -cells_per_support; o <= cells_per_support; ++o) {
                int m = centre[Axis] + o;
                Real s = 0.0;
                if (m < 0 || m >= n) {
                    if (!grid_.periodic[Axis]) continue;
                    s = (m < 0) ? grid_.extent[Axis] : -grid_.extent[Axis];
                    m = (m + n) % n;
                }
                c[Axis] = m;
                shift[Axis] = s;
                visit_axis<Axis - 1, Half>(k, centre, c, shift, ahead || o > 0, leaf);
            }
            c[Axis] = centre[Axis];
            shift[Axis] = 0.0;
        }
    }

    template <class L>
    void visit_row(const std::array<int, Dim>& centre, std::array<int, Dim>& c, Vec<Dim>& shift, L& leaf) const {
        const int n = grid_.cells[0];
        const int lo = centre[0] - cells_per_support, hi = centre[0] + cells_per_support;
        if (!grid_.periodic[0] || (lo >= 0 && hi < n)) {
            c[0] = std::max(lo, 0);
            const std::uint32_t begin = cell_start_[grid_.linear(c)];
            c[0] = std::min(hi, n - 1);
            const std::uint32_t end = cell_start_[grid_.linear(c) + 1];
            leaf(begin, end, shift);
        } else {
            for (int k = lo; k <= hi; ++k) {
                c[0] = (k + n) % n;
                shift[0] = (k < 0) ? grid_.extent[0] : (k >= n ? -grid_.extent[0] : 0.0);
                const std::size_t cell = grid_.linear(c);
                leaf(cell_start_[cell], cell_start_[cell + 1], shift);
            }
            shift[0] = 0.0;
        }
        c[0] = centre[0];
    }

    template <class F>
    void scan(const Vec<Dim>& x, const std::vector<Vec<Dim>>& points, std::uint32_t begin, std::uint32_t end,
              const Vec<Dim>& shift, F& f) const {
        const Vec<Dim> xs = x + shift;
        for (std::uint32_t j = begin; j < end; ++j) {
#if SPHLAB_CELL_INDEX_ONLY
            const std::uint32_t p = index_[j];
#else
            const std::uint32_t p = j;
#endif
            const Vec<Dim> dx = xs - points[p];
            const Real r2 = dx.squaredNorm();
            if (r2 < support2_) f(p, dx, r2);
        }
    }

    Grid<Dim> grid_;
    Real support2_ = 1.0, skin_ = 0.0;
    std::uint64_t sort_id_ = 0;
    std::vector<std::uint32_t> cell_start_, cursor_, keys_, sorted_cell_;
    ColourTiles<Dim> tiles_;
#if SPHLAB_CELL_INDEX_ONLY
    std::vector<std::uint32_t> index_;
#endif
};

}  // namespace sphlab

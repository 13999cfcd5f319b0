// The parallel schedule of the cell list's half stencil: the cells are grouped into tiles, and
// the tiles are coloured so that the points of two tiles of one colour reach (through
// CellList::for_each_forward_neighbour_of) disjoint sets of cells. A pass that adds each pair's
// terms to both points runs the tiles of one colour in parallel, one thread per tile, colour
// after colour: no two threads write to one point, and every point receives its terms in the
// same order on any number of threads. Tiles of a few cells keep a thread's points together in
// memory (the rows of a tile are contiguous ranges of the cell-ordered storage).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#ifndef SPHLAB_TILE_EDGE
#define SPHLAB_TILE_EDGE 0
#endif
#ifndef SPHLAB_TILE_EDGE_X
#define SPHLAB_TILE_EDGE_X 0
#endif
#ifndef SPHLAB_TILE_EDGE_SLOW
#define SPHLAB_TILE_EDGE_SLOW 0
#endif

namespace sphlab {

template <int Dim>
class ColourTiles {
public:
    // The half stencil of a point reaches R cells on either side along every axis but the
    // slowest, and R cells ahead along the slowest. Tiles at least 2R cells long (R along the
    // slowest axis) coloured by tile coordinate modulo 2 keep a whole tile between two tiles of one
    // colour, so what they reach is disjoint. The cells of an axis are shared out evenly (tile
    // lengths differ by one at most). On a periodic axis the last tile wraps onto the first, so
    // the tile count there is made even (one tile more, or one fewer where the tiles would get
    // too short): an odd count would need a third colour, and a small periodic box, three tiles
    // per axis, would run one tile per colour, with nothing to share between threads.
    void build(const std::array<int, Dim>& cells, const std::array<bool, Dim>& periodic, int reach,
               const std::vector<std::uint32_t>& cell_start) {
        std::array<int, Dim> count{}, colours{};
        std::size_t total = 1, tile_total = 1;
        for (int a = 0; a < Dim; ++a) {
            const int shortest = (a == Dim - 1 ? 1 : 2) * reach;
            count[a] = std::max(1, cells[a] / std::max(tile_length(a, cells[a], reach), shortest));
            if (periodic[a] && count[a] % 2 == 1 && count[a] > 1)
                count[a] += cells[a] / (count[a] + 1) >= shortest ? 1 : -1;
            colours[a] = count[a] == 1 ? 1 : 2;
            total *= static_cast<std::size_t>(colours[a]);
            tile_total *= static_cast<std::size_t>(count[a]);
        }
        ranges_.clear();
        tile_first_range_.clear();
        tile_colour_.clear();
        std::array<int, Dim> t{};
        for (std::size_t tile = 0; tile < tile_total; ++tile) {
            std::array<int, Dim> lo{}, hi{};  // the tile's cells, inclusive
            std::size_t q = 0;
            for (int a = Dim - 1; a >= 0; --a) {
                lo[a] = static_cast<int>(static_cast<long long>(t[a]) * cells[a] / count[a]);
                hi[a] = static_cast<int>(static_cast<long long>(t[a] + 1) * cells[a] / count[a]) - 1;
                q = q * static_cast<std::size_t>(colours[a]) + static_cast<std::size_t>(t[a] % 2);
            }
            const std::size_t first = ranges_.size();
            add_rows(cells, cell_start, lo, hi);
            if (ranges_.size() > first) {
                tile_first_range_.push_back(static_cast<std::uint32_t>(first));
                tile_colour_.push_back(static_cast<std::uint32_t>(q));
            }
            for (int a = 0; a < Dim && ++t[a] == count[a]; ++a) t[a] = 0;  // next tile, x fastest
        }
        tile_first_range_.push_back(static_cast<std::uint32_t>(ranges_.size()));
        // The tiles of each colour, in increasing tile order.
        colour_start_.assign(total + 1, 0);
        for (std::uint32_t q : tile_colour_) ++colour_start_[q + 1];
        for (std::size_t q = 1; q <= total; ++q) colour_start_[q] += colour_start_[q - 1];
        order_.resize(tile_colour_.size());
        std::vector<std::uint32_t>& cursor = scratch_;
        cursor.assign(colour_start_.begin(), colour_start_.end() - 1);
        for (std::size_t k = 0; k < tile_colour_.size(); ++k) order_[cursor[tile_colour_[k]]++] = static_cast<std::uint32_t>(k);
    }

    std::size_t colour_count() const { return colour_start_.empty() ? 0 : colour_start_.size() - 1; }
    // The tiles of colour q are tile(colour_begin(q)) .. tile(colour_begin(q + 1) - 1).
    std::size_t colour_begin(std::size_t q) const { return colour_start_[q]; }
    std::uint32_t tile(std::size_t k) const { return order_[k]; }
    // A tile's lowest stored point (its first row's first). Within a colour the tiles come in
    // increasing order of it (x fastest, the slowest axis last, as the storage).
    std::uint32_t first_point(std::uint32_t tile) const { return ranges_[tile_first_range_[tile]][0]; }

    // Calls f(k) for the stored points k of a tile, in storage order.
    template <class F>
    void for_each_point(std::uint32_t tile, F&& f) const {
        for (std::uint32_t r = tile_first_range_[tile]; r < tile_first_range_[tile + 1]; ++r)
            for (std::uint32_t k = ranges_[r][0]; k < ranges_[r][1]; ++k) f(k);
    }

private:
    // Tile edge in cells per unit reach. Benchmark lever SPHLAB_TILE_EDGE (python -m
    // sphlab.bench_levers): 0 is the default, 4 in 2-D and 2 in 3-D.
    static constexpr int base_edge = SPHLAB_TILE_EDGE > 0 ? SPHLAB_TILE_EDGE : (Dim == 2 ? 4 : 2);
    // Along x, where a tile's rows are contiguous ranges of the storage, tiles are longer where
    // the axis has room (SPHLAB_TILE_EDGE_X cells per unit reach, default 16; -1: whole rows):
    // measured 9-20 % faster than 4 on one thread on the matched DualSPHysics case (259 cells
    // along x), 1-13 % on two (docs/performance.md, "Session 20").
    // SPHLAB_TILE_EDGE_SLOW (default base_edge) sets the slowest axis alone.
    static constexpr int long_edge_x = SPHLAB_TILE_EDGE_X != 0 ? SPHLAB_TILE_EDGE_X : 16;
    static constexpr int edge_slow = SPHLAB_TILE_EDGE_SLOW > 0 ? SPHLAB_TILE_EDGE_SLOW : base_edge;
    static constexpr int min_tiles_x = 8;

    // The tile length in cells along axis a of `cells_a` cells (before the periodic adjustment):
    // base_edge cells per unit reach (edge_slow on the slowest axis); along x long_edge_x where
    // that leaves at least min_tiles_x tiles (smaller boxes, 2-D at 1e4 particles and the 3-D
    // scenes measured, ran as fast or faster with the short tiles).
    static int tile_length(int a, int cells_a, int reach) {
        if (a == 0 && long_edge_x < 0) return cells_a;
        const int base = (a == Dim - 1 ? edge_slow : base_edge) * reach;
        if (a != 0 || cells_a < min_tiles_x * long_edge_x * reach) return base;
        return std::max(base, long_edge_x * reach);
    }

    // One contiguous range of stored points per row of cells along x (rows with none skipped).
    void add_rows(const std::array<int, Dim>& cells, const std::vector<std::uint32_t>& cell_start,
                  const std::array<int, Dim>& lo, const std::array<int, Dim>& hi) {
        std::array<int, Dim> c = lo;
        while (true) {
            std::size_t lin = static_cast<std::size_t>(c[Dim - 1]);
            for (int a = Dim - 2; a >= 1; --a) lin = lin * static_cast<std::size_t>(cells[a]) + static_cast<std::size_t>(c[a]);
            lin *= static_cast<std::size_t>(cells[0]);  // the linear index of cell (0, c[1], ...)
            const std::uint32_t begin = cell_start[lin + static_cast<std::size_t>(lo[0])];
            const std::uint32_t end = cell_start[lin + static_cast<std::size_t>(hi[0]) + 1];
            if (end > begin) ranges_.push_back({begin, end});
            int a = 1;
            for (; a < Dim; ++a) {
                if (++c[a] <= hi[a]) break;
                c[a] = lo[a];
            }
            if (a == Dim) return;
        }
    }

    std::vector<std::array<std::uint32_t, 2>> ranges_;  // [begin, end) of stored points per row
    std::vector<std::uint32_t> tile_first_range_;       // per non-empty tile, into ranges_ (+ end)
    std::vector<std::uint32_t> tile_colour_;            // per non-empty tile
    std::vector<std::uint32_t> colour_start_, order_, scratch_;
};

}  // namespace sphlab

// Lists of candidate pairs kept from one sort to the next (Verlet lists over the cell list): after
// a sort, a stencil of cells around every point is scanned once for the points within the support
// plus the cells' skin. Until the next sort no point moves by half the skin (Grid::skin), so every
// pair within the support is among those candidates, and a search then tests only them.
// The candidates keep the cell scan's order, so a pass over them meets the neighbours in the
// order the cell list's own search does. Standalone like the cell list; the stencils are
// half_pair_list.hpp (each pair once) and mirror_pair_list.hpp (the images across a symmetry plane),
// checked against brute force by tests/test_neighbour_skin.py after moves of up to half the skin.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <omp.h>

#include "sphlab/neighbours/cell_list.hpp"

#ifndef SPHLAB_SHIFT_EVERY_CANDIDATE
#define SPHLAB_SHIFT_EVERY_CANDIDATE 0
#endif

namespace sphlab {

template <int Dim>
class CandidateList {
public:
    // Point k's candidates: j[0 .. count), with shift[c] the code of the minimum-image shift to add
    // to the point searched from (shift_vector); shift is null where no candidate of k lies across
    // a periodic face (every point of a scene without periodic axes, and most of one with them),
    // so that a search skips the shift for them.
    struct Candidates {
        const std::uint32_t* j;
        const std::uint8_t* shift;
        std::uint32_t count;
    };

    Candidates of(std::uint32_t k) const {
        const Chunk& c = chunks_[k >> chunk_shift_];
        const std::uint32_t f = first_[k];
        const bool last = ((k + 1) & chunk_mask()) == 0 || k + 1 == first_.size();  // of its chunk
        const std::uint32_t end = last ? static_cast<std::uint32_t>(c.j.size()) : first_[k + 1];
        return {c.j.data() + f, periodic_ && wraps_[k] ? c.shift.data() + f : nullptr, end - f};
    }
    const Vec<Dim>& shift_vector(std::uint8_t code) const { return shifts_[code]; }

protected:
    // Whether the list was built from the cells' current sort for these points.
    bool current(const CellList<Dim>& cells, std::size_t n) const {
        return built_for_ == cells.sort_id() && first_.size() == n;
    }

    // Rebuilds the list: stencil(k, visit) calls visit(x, begin, end, shift) for each range of
    // stored points [begin, end) to scan for point k, with x the point searched from and shift
    // the minimum-image shift to add to it; keep(k, j): whether the pair matters.
    template <class Stencil, class Keep>
    void build(const CellList<Dim>& cells, const std::vector<Vec<Dim>>& points, Stencil& stencil, Keep& keep) {
        const Grid<Dim>& grid = cells.grid();
        periodic_ = std::any_of(grid.periodic.begin(), grid.periodic.end(), [](bool p) { return p; });
        for (int code = 0; code < shift_codes; ++code)
            for (int a = 0, rest = code; a < Dim; ++a, rest /= 3) shifts_[code][a] = (rest % 3 - 1) * grid.extent[a];
        // A pair within the support at a later step was within support + skin at the sort (each
        // point moved less than half the skin); the relative 1e-9 covers the rounding of both.
        const Real reach = grid.support + cells.skin();
        const Real reach2 = std::isfinite(reach) ? reach * reach * (1.0 + 1e-9) : std::numeric_limits<Real>::infinity();
        const std::uint32_t n = static_cast<std::uint32_t>(points.size());
        first_.resize(n);
        if (periodic_) wraps_.resize(n);
        chunk_shift_ = chunk_shift_for(n, omp_get_max_threads());
        const std::uint32_t chunk_points = 1u << chunk_shift_;
        const std::ptrdiff_t chunks = (static_cast<std::ptrdiff_t>(n) + chunk_points - 1) / chunk_points;
        chunks_.resize(static_cast<std::size_t>(chunks));
#pragma omp parallel for schedule(dynamic, 1)
        for (std::ptrdiff_t c = 0; c < chunks; ++c) {
            Chunk& chunk = chunks_[static_cast<std::size_t>(c)];
            // Filled as locals (their buffers kept from the last build): each push_back writes the
            // vector's end, and the Chunk objects of neighbouring chunks, which the other threads
            // fill, share cache lines. Filled in place, the list's build did 1.36-1.51x the work
            // on 2 threads that it did on 1 (docs/performance.md, "Session 25").
            std::vector<std::uint32_t> j = std::move(chunk.j);
            std::vector<std::uint8_t> codes = std::move(chunk.shift);
            j.clear();
            codes.clear();
            const std::uint32_t end = std::min<std::uint32_t>(n, static_cast<std::uint32_t>(c + 1) * chunk_points);
            for (std::uint32_t k = static_cast<std::uint32_t>(c) * chunk_points; k < end; ++k) {
                first_[k] = static_cast<std::uint32_t>(j.size());
                bool wraps = every_candidate_shifted;
                stencil(k, [&](const Vec<Dim>& x, std::uint32_t begin, std::uint32_t stop, const Vec<Dim>& shift) {
                    const Vec<Dim> xs = x + shift;
                    const std::uint8_t code = shift_code(shift);
                    const bool shifted = code != no_shift_code;
                    for (std::uint32_t q = begin; q < stop; ++q) {
                        if (!((xs - points[q]).squaredNorm() < reach2) || !keep(k, q)) continue;
                        j.push_back(q);
                        if (periodic_) {
                            codes.push_back(code);
                            wraps = wraps || shifted;
                        }
                    }
                });
                if (periodic_) wraps_[k] = wraps;
            }
            chunk.j = std::move(j);
            chunk.shift = std::move(codes);
        }
        built_for_ = cells.sort_id();
    }

    // Points per chunk (one thread builds a chunk): 2048, or fewer where that would leave fewer
    // than 8 chunks per thread (at least 256). 10 040 points made 5 chunks of 2048, shared 3 : 2
    // by two threads, so the build ran at most 1.63x faster on 2 (docs/performance.md, "Session 26").
    // The candidates, and so the results, do not depend on it.
    static int chunk_shift_for(std::uint32_t n, int threads) {
        int shift = max_chunk_shift;
        while (shift > min_chunk_shift && (n >> shift) < 8u * static_cast<std::uint32_t>(std::max(1, threads))) --shift;
        return shift;
    }

private:
    static constexpr int max_chunk_shift = 11, min_chunk_shift = 8;  // 2048 and 256 points
    std::uint32_t chunk_mask() const { return (1u << chunk_shift_) - 1u; }
    static constexpr int shift_codes = Dim == 2 ? 9 : 27;  // 3 per axis: -extent, 0, +extent
    static constexpr std::uint8_t no_shift_code = (shift_codes - 1) / 2;  // the middle code: digit 1 on every axis
    // Benchmark variant SPHLAB_SHIFT_EVERY_CANDIDATE=1: every point of a periodic scene reads its
    // candidates' shifts, as before the per-point flag.
    static constexpr bool every_candidate_shifted = SPHLAB_SHIFT_EVERY_CANDIDATE != 0;

    struct Chunk {
        std::vector<std::uint32_t> j;
        std::vector<std::uint8_t> shift;
    };

    static std::uint8_t shift_code(const Vec<Dim>& shift) {
        int code = 0;
        for (int a = Dim - 1; a >= 0; --a) code = 3 * code + (shift[a] > 0.0 ? 2 : shift[a] < 0.0 ? 0 : 1);
        return static_cast<std::uint8_t>(code);
    }

    std::uint64_t built_for_ = 0;  // the sort_id the list was built for (0: none)
    bool periodic_ = false;
    int chunk_shift_ = max_chunk_shift;  // log2 of the points per chunk of the last build
    std::array<Vec<Dim>, shift_codes> shifts_{};
    std::vector<Chunk> chunks_;
    std::vector<std::uint32_t> first_;  // per point: where its candidates start in its chunk
    std::vector<std::uint8_t> wraps_;   // per point (periodic scenes): whether a candidate is shifted
};

}  // namespace sphlab

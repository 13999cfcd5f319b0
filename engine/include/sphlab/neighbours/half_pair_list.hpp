// The half stencil's candidate pairs (candidate_list.hpp): each point lists the points within
// the support plus the skin that the cell list's half stencil (for_each_forward_range_of) reaches,
// so that over all points every pair is listed once. By volume 5 in 6 of the candidates are
// neighbours in 2-D with a 10 % skin, against 1 in 3.5 of the cells' points. The candidates keep
// the half stencil's order: a pass over them meets the neighbours in the order
// for_each_forward_neighbour_of does, bitwise the results of scanning the cells.
#pragma once

#include "sphlab/neighbours/candidate_list.hpp"

namespace sphlab {

template <int Dim>
class HalfPairList : public CandidateList<Dim> {
public:
    // Rebuilds the list from the points as last sorted, unless it was built since that sort
    // (CellList::sort_id). keep(k, j): whether the pair of point k and its candidate j matters
    // (e.g. two walls never interact). Call it only while the points sit where they were sorted.
    template <class Keep>
    void update(const CellList<Dim>& cells, const std::vector<Vec<Dim>>& points, Keep&& keep) {
        if (this->current(cells, points.size())) return;
        auto stencil = [&](std::uint32_t k, auto&& visit) {
            const Vec<Dim>& x = points[k];
            cells.for_each_forward_range_of(k, [&](std::uint32_t begin, std::uint32_t stop, const Vec<Dim>& shift) {
                visit(x, begin, stop, shift);
            });
        };
        this->build(cells, points, stencil, keep);
    }
};

}  // namespace sphlab

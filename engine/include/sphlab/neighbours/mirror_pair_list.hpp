// The candidate pairs across a symmetry plane (candidate_list.hpp): each point k within the
// support plus the skin of the plane lists every point j (itself included) within that reach of
// its mirror image R x_k, the image reflected across the plane. Every pair of a point and the
// image of another is listed from both ends, as a gather loop sums it: x_k - R x_j = R (R x_k - x_j),
// so a pass evaluates the pair of the image R x_k and the real x_j and reflects the result.
// Points farther from the plane have no candidates. The plane must lie on a face of the cells'
// domain (Grid::lower or Grid::upper along the axis), so that the points in reach of an image
// outside the domain are in the cells next to that face.
#pragma once

#include <cmath>

#include "sphlab/neighbours/candidate_list.hpp"

namespace sphlab {

template <int Dim>
class MirrorPairList : public CandidateList<Dim> {
public:
    // The mirror image of x across the plane x[axis] = plane.
    static Vec<Dim> image(Vec<Dim> x, int axis, Real plane) {
        x[axis] = 2.0 * plane - x[axis];
        return x;
    }

    // Rebuilds the list from the points as last sorted, unless it was built since that sort
    // (CellList::sort_id) for the same plane. keep(k, j): whether point k sees the image of j.
    template <class Keep>
    void update(const CellList<Dim>& cells, const std::vector<Vec<Dim>>& points, int axis, Real plane, Keep&& keep) {
        if (this->current(cells, points.size()) && axis == axis_ && plane == plane_) return;
        axis_ = axis;
        plane_ = plane;
        const Real reach = cells.grid().support + cells.skin();
        auto stencil = [&](std::uint32_t k, auto&& visit) {
            if (!(std::abs(points[k][axis] - plane) < reach)) return;
            const Vec<Dim> x = image(points[k], axis, plane);
            cells.for_each_range_around(x, [&](std::uint32_t begin, std::uint32_t stop, const Vec<Dim>& shift) {
                visit(x, begin, stop, shift);
            });
        };
        this->build(cells, points, stencil, keep);
    }

private:
    int axis_ = -1;
    Real plane_ = 0.0;
};

}  // namespace sphlab

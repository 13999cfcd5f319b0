// The standalone neighbour search, exposed so it can be tested against brute force.
#include "common.hpp"
#include "sphlab/neighbours/cell_list.hpp"

namespace sphlab::bindings {

namespace {

template <int Dim>
py::tuple pairs(const py::array_t<Real, py::array::c_style | py::array::forcecast>& points, const Vec<Dim>& lower,
                const Vec<Dim>& upper, const std::array<bool, Dim>& periodic, Real support, bool half) {
    std::vector<Vec<Dim>> pts = to_points<Dim>(points, "points");
    CellList<Dim> cells;
    cells.configure(Grid<Dim>::make(lower, upper, periodic, support));
    std::vector<std::uint32_t> order;
    cells.sort(pts, order);
    // The points as the cell list expects them stored, and the original index of each.
    std::vector<Vec<Dim>> sorted(pts.size());
    std::vector<std::uint32_t> original(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k) {
        original[k] = CellList<Dim>::needs_permute ? order[k] : static_cast<std::uint32_t>(k);
        sorted[k] = pts[original[k]];
    }
    std::vector<std::int64_t> first, second;
    for (std::size_t k = 0; k < sorted.size(); ++k) {
        if (half) {  // every pair once, from the half stencil: both orders reported as (min, max)
#if SPHLAB_CELL_INDEX_ONLY
            throw std::invalid_argument("half: the half stencil needs the points stored in cell order");
#else
            cells.for_each_forward_neighbour_of(static_cast<std::uint32_t>(k), sorted,
                                                [&](std::uint32_t j, const Vec<Dim>&, Real) {
                first.push_back(std::min(original[k], original[j]));
                second.push_back(std::max(original[k], original[j]));
            });
            continue;
#endif
        }
        cells.for_each_neighbour(sorted[k], sorted, [&](std::uint32_t j, const Vec<Dim>&, Real) {
            const std::int64_t a = original[k], b = original[j];
            if (a < b) { first.push_back(a); second.push_back(b); }
        });
    }
    return py::make_tuple(copy_reshaped(first, {static_cast<py::ssize_t>(first.size())}),
                          copy_reshaped(second, {static_cast<py::ssize_t>(second.size())}));
}

}  // namespace

void bind_neighbours(py::module_& m) {
    m.def("neighbour_pairs_2d", &pairs<2>, py::arg("points"), py::arg("lower"), py::arg("upper"), py::arg("periodic"),
          py::arg("support"), py::arg("half") = false,
          "All pairs (i < j) closer than support, by the cell-linked list (minimum image); half=True "
          "uses the half stencil, which must report each pair exactly once.");
    m.def("neighbour_pairs_3d", &pairs<3>, py::arg("points"), py::arg("lower"), py::arg("upper"), py::arg("periodic"),
          py::arg("support"), py::arg("half") = false,
          "All pairs (i < j) closer than support, by the cell-linked list (minimum image); half=True "
          "uses the half stencil, which must report each pair exactly once.");
}

}  // namespace sphlab::bindings

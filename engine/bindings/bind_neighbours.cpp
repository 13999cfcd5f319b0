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

#if !SPHLAB_CELL_INDEX_ONLY
// The half stencil's colour classes as a half-pair pass walks them: per listed cell its colour
// and its points (original indices), and per visited pair the colour and the cells of the point
// the stencil starts from and of the neighbour, so a test can check that the cells of one colour
// write to disjoint cells and that every point is listed once.
template <int Dim>
py::dict colouring(const py::array_t<Real, py::array::c_style | py::array::forcecast>& points, const Vec<Dim>& lower,
                   const Vec<Dim>& upper, const std::array<bool, Dim>& periodic, Real support) {
    std::vector<Vec<Dim>> pts = to_points<Dim>(points, "points");
    CellList<Dim> cells;
    cells.configure(Grid<Dim>::make(lower, upper, periodic, support));
    std::vector<std::uint32_t> order;
    cells.sort(pts, order);
    std::vector<Vec<Dim>> sorted(pts.size());
    for (std::size_t k = 0; k < pts.size(); ++k) sorted[k] = pts[order[k]];
    std::vector<std::int64_t> cell_colour, cell_index, point_cell_slot, point_original, pair_colour, pair_source,
        pair_target;
    std::vector<std::int64_t> cell_of_stored(pts.size(), -1);
    const std::uint32_t* listed = cells.colour_cells_data();
    for (std::size_t q = 0; q < cells.colour_count(); ++q)
        for (std::size_t c = cells.colour_begin(q); c < cells.colour_begin(q + 1); ++c)
            for (std::uint32_t k = cells.cell_begin(listed[c]); k < cells.cell_begin(listed[c] + 1); ++k)
                cell_of_stored[k] = listed[c];
    for (std::size_t q = 0; q < cells.colour_count(); ++q)
        for (std::size_t c = cells.colour_begin(q); c < cells.colour_begin(q + 1); ++c) {
            const std::uint32_t cell = listed[c];
            cell_colour.push_back(static_cast<std::int64_t>(q));
            cell_index.push_back(cell);
            for (std::uint32_t k = cells.cell_begin(cell); k < cells.cell_begin(cell + 1); ++k) {
                point_cell_slot.push_back(static_cast<std::int64_t>(cell_index.size() - 1));
                point_original.push_back(order[k]);
                cells.for_each_forward_neighbour_of(k, sorted, [&](std::uint32_t j, const Vec<Dim>&, Real) {
                    pair_colour.push_back(static_cast<std::int64_t>(q));
                    pair_source.push_back(cell);
                    pair_target.push_back(cell_of_stored[j]);
                });
            }
        }
    auto arr = [](const std::vector<std::int64_t>& v) {
        return copy_reshaped(v, {static_cast<py::ssize_t>(v.size())});
    };
    py::dict out;
    out["colour_count"] = cells.colour_count();
    out["cell_colour"] = arr(cell_colour);
    out["cell"] = arr(cell_index);
    out["point_cell_slot"] = arr(point_cell_slot);
    out["point"] = arr(point_original);
    out["pair_colour"] = arr(pair_colour);
    out["pair_source_cell"] = arr(pair_source);
    out["pair_target_cell"] = arr(pair_target);
    return out;
}
#endif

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
#if !SPHLAB_CELL_INDEX_ONLY
    m.def("half_stencil_colouring_2d", &colouring<2>, py::arg("points"), py::arg("lower"), py::arg("upper"),
          py::arg("periodic"), py::arg("support"),
          "The colour classes of the half stencil and the cells each colour's pairs write to (for tests).");
    m.def("half_stencil_colouring_3d", &colouring<3>, py::arg("points"), py::arg("lower"), py::arg("upper"),
          py::arg("periodic"), py::arg("support"),
          "The colour classes of the half stencil and the cells each colour's pairs write to (for tests).");
#endif
}

}  // namespace sphlab::bindings

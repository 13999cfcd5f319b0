// Shared helpers for the binding files (no physics here).
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "sphlab/core/types.hpp"

namespace sphlab::bindings {

namespace py = pybind11;

// Copies an (N, Dim) float array into a vector of Vec<Dim>, naming the argument on bad shapes.
template <int Dim>
std::vector<Vec<Dim>> to_points(const py::array_t<Real, py::array::c_style | py::array::forcecast>& a,
                                const std::string& name) {
    if (a.ndim() != 2 || a.shape(1) != Dim)
        throw std::invalid_argument(name + ": expected an array of shape (N, " + std::to_string(Dim) + ")");
    std::vector<Vec<Dim>> out(static_cast<std::size_t>(a.shape(0)));
    auto r = a.unchecked<2>();
    for (py::ssize_t i = 0; i < a.shape(0); ++i)
        for (int d = 0; d < Dim; ++d) out[i][d] = r(i, d);
    return out;
}

template <class T>
std::vector<T> to_vector(const py::array_t<T, py::array::c_style | py::array::forcecast>& a, std::size_t n,
                         const std::string& name) {
    if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
        throw std::invalid_argument(name + ": expected a 1-D array of length " + std::to_string(n));
    return std::vector<T>(a.data(), a.data() + n);
}

// A numpy view (no copy) of a std::vector, kept alive by `owner`.
template <class T>
py::array view(std::vector<T>& v, py::handle owner) {
    return py::array_t<T>({static_cast<py::ssize_t>(v.size())}, {static_cast<py::ssize_t>(sizeof(T))}, v.data(), owner);
}

template <int Dim>
py::array view(std::vector<Vec<Dim>>& v, py::handle owner) {
    return py::array_t<Real>({static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(Dim)},
                             {static_cast<py::ssize_t>(sizeof(Vec<Dim>)), static_cast<py::ssize_t>(sizeof(Real))},
                             v.empty() ? nullptr : v[0].data(), owner);
}

// A numpy copy of a flat buffer reshaped to `shape`.
template <class T>
py::array copy_reshaped(const std::vector<T>& v, std::vector<py::ssize_t> shape) {
    py::array_t<T> out(shape);
    std::copy(v.begin(), v.end(), out.mutable_data());
    return out;
}

void bind_kernels(py::module_& m);
void bind_neighbours(py::module_& m);
void bind_config(py::module_& m);
void bind_simulation(py::module_& m);
void bind_boundaries(py::module_& m);
void bind_threads(py::module_& m);

}  // namespace sphlab::bindings

// Kernel evaluation for tests and analysis.
#include <cmath>

#include "common.hpp"
#include "sphlab/core/config.hpp"
#include "sphlab/kernels/cubic_spline.hpp"
#include "sphlab/kernels/wendland.hpp"

namespace sphlab::bindings {

namespace {

template <class Kernel>
py::array_t<Real> evaluate(const Kernel& k, const py::array_t<Real, py::array::forcecast>& r, bool gradient) {
    py::array_t<Real> out(r.size());
    const Real* in = r.data();
    Real* o = out.mutable_data();
    for (py::ssize_t i = 0; i < r.size(); ++i) {
        const Real x = in[i];
        o[i] = gradient ? (x < k.support() ? k.gradient_factor(x) * x : 0.0) : k.value(x);
    }
    return out;
}

py::array_t<Real> kernel_eval(KernelType type, int dim, const py::array_t<Real, py::array::forcecast>& r, Real h,
                              bool gradient) {
    if (!(h > 0.0) || !std::isfinite(h)) throw std::invalid_argument("smoothing_length must be positive and finite");
    if (dim != 2 && dim != 3) throw std::invalid_argument("dim must be 2 or 3");
    if (type == KernelType::wendland)
        return dim == 2 ? evaluate(WendlandC2<2>(h), r, gradient) : evaluate(WendlandC2<3>(h), r, gradient);
    return dim == 2 ? evaluate(CubicSpline<2>(h), r, gradient) : evaluate(CubicSpline<3>(h), r, gradient);
}

}  // namespace

void bind_kernels(py::module_& m) {
    m.def("kernel_value", [](KernelType t, int dim, const py::array_t<Real, py::array::forcecast>& r, Real h) {
        return kernel_eval(t, dim, r, h, false);
    }, py::arg("kernel"), py::arg("dim"), py::arg("r"), py::arg("smoothing_length"),
       "W(r) for distances r (support radius 2h).");
    m.def("kernel_derivative", [](KernelType t, int dim, const py::array_t<Real, py::array::forcecast>& r, Real h) {
        return kernel_eval(t, dim, r, h, true);
    }, py::arg("kernel"), py::arg("dim"), py::arg("r"), py::arg("smoothing_length"),
       "dW/dr for distances r.");
}

}  // namespace sphlab::bindings

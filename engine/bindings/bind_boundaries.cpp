// Open-boundary zones (inlets and outlets, thesis Sec. 6.1) and their option enums.
#include "common.hpp"
#include "sphlab/boundaries/open_boundary.hpp"

namespace sphlab::bindings {

namespace {

template <int Dim>
void bind_zone_dim(py::module_& m, const std::string& suffix) {
    using Z = OpenBoundaryZone<Dim>;
    py::class_<Z>(m, ("OpenBoundaryZone" + suffix).c_str(),
                  "A planar inlet or outlet: buffer from `threshold` outwards (`outward` = +1/-1 along `axis`) "
                  "for `breadth` metres, spanning [lower, upper) across.")
        .def(py::init<>())
        .def_readwrite("name", &Z::name)
        .def_readwrite("type", &Z::type)
        .def_readwrite("axis", &Z::axis)
        .def_readwrite("outward", &Z::outward)
        .def_readwrite("threshold", &Z::threshold)
        .def_readwrite("breadth", &Z::breadth)
        .def_readwrite("lower", &Z::lower)
        .def_readwrite("upper", &Z::upper)
        .def_readwrite("density", &Z::density)
        .def_readwrite("inlet_density", &Z::inlet_density)
        .def_readwrite("outlet_mode", &Z::outlet_mode)
        .def_readwrite("extrapolate_pressure", &Z::extrapolate_pressure);
}

}  // namespace

void bind_boundaries(py::module_& m) {
    py::enum_<OpenBoundaryType>(m, "OpenBoundaryType")
        .value("inlet", OpenBoundaryType::inlet)
        .value("outlet", OpenBoundaryType::outlet);
    py::enum_<InletDensity>(m, "InletDensity")
        .value("prescribed", InletDensity::prescribed)
        .value("continuity", InletDensity::continuity)
        .value("extrapolated", InletDensity::extrapolated);
    py::enum_<OutletMode>(m, "OutletMode")
        .value("remove", OutletMode::remove)
        .value("extrapolate", OutletMode::extrapolate);
    bind_zone_dim<2>(m, "2D");
    bind_zone_dim<3>(m, "3D");
}

}  // namespace sphlab::bindings

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Eigen: a system Eigen3 if present, else the headers shipped by the cmeel-eigen build requirement.
find_package(Eigen3 3.3 CONFIG QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / 'cmeel.prefix')"
    OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
  find_package(Eigen3 3.3 CONFIG REQUIRED NO_MODULE PATHS "${CMEEL_PREFIX}")
endif()
message(STATUS "Eigen3 ${Eigen3_VERSION} from ${Eigen3_DIR}")

# -fno-math-errno: sqrt need not set errno; -fno-trapping-math: floating-point operations raise
# no traps (the engine enables none and tests values, not flags), so a division under a condition
# may be evaluated in every vector lane and selected. Both let GCC vectorise the pair terms
# (solver/half_pair_batch.hpp); every operation still rounds as IEEE says: results are unchanged.
set(SPHLAB_OPT_FLAGS -O3 -fno-math-errno -fno-trapping-math)
# Extra flags for benchmark build variants only (python -m sphlab.bench_levers), e.g.
# "-march=native" or "-DSPHLAB_INTERACTION_SCHEDULE=1"; empty (the default) builds the release engine.
set(SPHLAB_EXTRA_FLAGS "" CACHE STRING "extra compiler flags of a benchmark build variant (default: none)")
if(SPHLAB_EXTRA_FLAGS)
  separate_arguments(SPHLAB_EXTRA_FLAG_LIST UNIX_COMMAND "${SPHLAB_EXTRA_FLAGS}")
  list(APPEND SPHLAB_OPT_FLAGS ${SPHLAB_EXTRA_FLAG_LIST})
endif()
string(JOIN " " SPHLAB_FLAGS_STRING ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${SPHLAB_OPT_FLAGS} ${OpenMP_CXX_FLAGS})

pybind11_add_module(_engine
  bindings/module.cpp
  bindings/bind_kernels.cpp
  bindings/bind_neighbours.cpp
  bindings/bind_config.cpp
  bindings/bind_boundaries.cpp
  bindings/bind_simulation.cpp
  bindings/bind_threads.cpp
  src/dispatch.cpp
  src/dispatch_2d.cpp
  src/dispatch_3d.cpp
  src/simulation.cpp
  src/simulation_sampling.cpp
  src/open_boundaries.cpp)
target_include_directories(_engine PRIVATE include)
target_link_libraries(_engine PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX)
target_compile_options(_engine PRIVATE ${SPHLAB_OPT_FLAGS} -Wall -Wextra)
target_compile_definitions(_engine PRIVATE
  SPHLAB_VERSION="${PROJECT_VERSION}"
  SPHLAB_COMPILER_FLAGS="${SPHLAB_FLAGS_STRING}"
  EIGEN_DONT_PARALLELIZE)
install(TARGETS _engine DESTINATION sphlab)

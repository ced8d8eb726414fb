cmake_minimum_required(VERSION 3.18)
project(jamode VERSION 0.1.0 LANGUAGES C CXX)

option(JAMODE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(JAMODE_BUILD_VALIDATE "Build the validation and benchmark programs" ON)
option(JAMODE_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
option(JAMODE_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# jamode-mpi, the same commands with --protocol ensembles spread over MPI
# ranks (README.md, docs/ARCHITECTURE.md). AUTO builds it when an MPI library
# is found, ON requires one, OFF never builds it. The jamode binary and the
# library never link MPI, whatever this says.
set(JAMODE_MPI AUTO CACHE STRING "Build jamode-mpi (AUTO: when MPI is found; ON: require MPI; OFF)")
set_property(CACHE JAMODE_MPI PROPERTY STRINGS AUTO ON OFF)
# The libFuzzer target of the packing reader and its test (tests/fuzz/,
# README.md). libFuzzer comes with clang, not GCC, so clang builds it in a
# sub-build of its own and this build keeps its compiler. AUTO builds it when
# a clang++ that links -fsanitize=fuzzer is found (JAMODE_FUZZ_CXX chooses
# one), ON requires one, OFF never builds it. Needs JAMODE_BUILD_TESTS.
set(JAMODE_FUZZ AUTO CACHE STRING "Build the fuzz target (AUTO: when clang++ with libFuzzer is found; ON: require it; OFF)")
set_property(CACHE JAMODE_FUZZ PROPERTY STRINGS AUTO ON OFF)

if(JAMODE_SANITIZE)
  # Every target, so that the tests, the CLI and the library agree; UBSan
  # findings abort, so a test that triggers one fails. GCC's "undefined"
  # leaves out float-cast-overflow (a double too large for its integer type),
  # which hostile files can reach, so it is named (clang includes it anyway).
  # scripts/sanitize.sh builds this and runs the suite.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow
                      -fno-sanitize-recover=undefined,float-cast-overflow
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS arkode cvode nvecserial sunlinsolklu)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(HDF5 REQUIRED COMPONENTS C)

add_library(jamode_warnings INTERFACE)
target_compile_options(jamode_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)

configure_file(include/jamode/core/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/jamode/core/version.hpp @ONLY)

# The physics and io library; the CLI and the tests link it.
add_library(jamode_lib STATIC
  src/geometry/affine.cpp
  src/geometry/cell_list.cpp
  src/packing/packing.cpp
  src/packing/generate.cpp
  src/system/force_field.cpp
  src/system/disk_system.cpp
  src/system/jacobian.cpp
  src/system/condensed_newton.cpp
  src/integrate/arkode_integrator.cpp
  src/integrate/cvode_integrator.cpp
  src/integrate/condensed_solver.cpp
  src/integrate/verlet_integrator.cpp
  src/integrate/euler_integrator.cpp
  src/integrate/discrete_contacts.cpp
  src/integrate/fire_integrator.cpp
  src/integrate/hybrid_integrator.cpp
  src/integrate/event_locator.cpp
  src/minimize/minimizer.cpp
  src/integrate/backends.cpp
  src/protocols/protocol.cpp
  src/protocols/compression.cpp
  src/protocols/shear.cpp
  src/protocols/rejam.cpp
  src/protocols/ensemble.cpp
  src/protocols/checkpoint.cpp
  src/analysis/measurements.cpp
  src/analysis/compare.cpp
  src/analysis/statistics.cpp
  src/analysis/hit_and_run.cpp
  src/analysis/nullspace.cpp
  src/io/atomic_file.cpp
  src/io/hdf5_handle.cpp
  src/io/packing_file.cpp
  src/io/record_bytes.cpp
  src/draw/svg.cpp
  src/cli/cli.cpp
  src/cli/cmd_generate.cpp
  src/cli/cmd_info.cpp
  src/cli/cmd_draw.cpp
  src/cli/cmd_relax.cpp
  src/cli/cmd_protocol.cpp
  src/cli/checkpoint_file.cpp
  src/cli/cmd_analyze.cpp
  src/cli/cmd_compare.cpp
  src/cli/table.cpp
  src/cli/cmd_nullspace.cpp
  src/cli/format.cpp
)
target_include_directories(jamode_lib PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_features(jamode_lib PUBLIC cxx_std_17)
target_link_libraries(jamode_lib
  PUBLIC Eigen3::Eigen
  PRIVATE jamode_warnings CLI11::CLI11 hdf5::hdf5
          SUNDIALS::arkode SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunlinsolklu)
if(JAMODE_NATIVE)
  # -ffp-contract=off: GCC would otherwise fuse a * b + c into one FMA
  # instruction wherever the CPU has one, which rounds once instead of twice
  # and so changes the bits of every trajectory against the portable build.
  target_compile_options(jamode_lib PUBLIC -march=native -ffp-contract=off)
endif()

add_executable(jamode src/cli/main.cpp)
target_link_libraries(jamode PRIVATE jamode_lib jamode_warnings)

# Serial HDF5 stays: under MPI only rank 0 touches files.
set(MPI_DETERMINE_LIBRARY_VERSION TRUE)  # to tell Open MPI's launcher apart
if(JAMODE_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS C)
elseif(JAMODE_MPI STREQUAL "AUTO")
  find_package(MPI QUIET COMPONENTS C)
  if(NOT MPI_C_FOUND)
    message(STATUS "MPI not found: jamode-mpi is not built (JAMODE_MPI=AUTO)")
  endif()
elseif(NOT JAMODE_MPI STREQUAL "OFF")
  message(FATAL_ERROR "JAMODE_MPI must be AUTO, ON or OFF (got '${JAMODE_MPI}')")
endif()
if(MPI_C_FOUND AND NOT JAMODE_MPI STREQUAL "OFF")
  # The tests start more ranks than a small machine has cores; Open MPI's
  # launcher needs to be told that this is fine (MPICH's allows it anyway).
  set(JAMODE_MPIEXEC_PREFLAGS "")
  if(MPI_C_LIBRARY_VERSION_STRING MATCHES "Open MPI")
    set(JAMODE_MPIEXEC_PREFLAGS "--oversubscribe")
  endif()
  add_library(jamode_mpi STATIC src/parallel/mpi_ensemble.cpp)
  target_link_libraries(jamode_mpi PUBLIC jamode_lib PRIVATE jamode_warnings MPI::MPI_C)
  # The C API from C++: keep mpi.h from pulling in the removed C++ bindings,
  # which would need the C++ MPI library.
  target_compile_definitions(jamode_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  add_executable(jamode-mpi src/cli/main_mpi.cpp)
  target_link_libraries(jamode-mpi PRIVATE jamode_mpi jamode_lib jamode_warnings)
  message(STATUS "jamode-mpi: built (MPI ${MPI_C_VERSION}, ${MPIEXEC_EXECUTABLE} ${JAMODE_MPIEXEC_PREFLAGS})")
endif()

if(JAMODE_BUILD_VALIDATE)
  add_subdirectory(validate)
endif()

if(JAMODE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

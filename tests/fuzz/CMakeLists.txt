# The fuzz targets: a project of its own, configured and built by the main
# build (tests/CMakeLists.txt, option JAMODE_FUZZ) with clang, so that the
# main build keeps its compiler. It compiles only the library sources the
# packing reader needs, instrumented for coverage (libFuzzer), AddressSanitizer
# and UndefinedBehaviorSanitizer; HDF5 is Debian's, not instrumented.
cmake_minimum_required(VERSION 3.18)
project(jamode_fuzz LANGUAGES C CXX)  # C: FindHDF5 needs it

if(NOT JAMODE_SOURCE_DIR OR NOT JAMODE_GENERATED_DIR)
  message(FATAL_ERROR "tests/fuzz is built by the main project (JAMODE_FUZZ), not on its own")
endif()

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(HDF5 REQUIRED COMPONENTS C)

# UBSan findings abort, so libFuzzer reports them as crashes; clang's
# "undefined" includes float-cast-overflow.
set(sanitizers address,undefined)
add_compile_options(-fsanitize=${sanitizers} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)

# What read_packings and measure() link. A link error here means the reader
# gained a dependency: add its source.
add_library(jamode_reader STATIC
  ${JAMODE_SOURCE_DIR}/src/io/packing_file.cpp
  ${JAMODE_SOURCE_DIR}/src/io/hdf5_handle.cpp
  ${JAMODE_SOURCE_DIR}/src/packing/packing.cpp
  ${JAMODE_SOURCE_DIR}/src/geometry/cell_list.cpp
  ${JAMODE_SOURCE_DIR}/src/system/force_field.cpp
  ${JAMODE_SOURCE_DIR}/src/analysis/measurements.cpp
)
target_compile_options(jamode_reader PRIVATE -fsanitize=fuzzer-no-link)
target_include_directories(jamode_reader PUBLIC ${JAMODE_SOURCE_DIR}/include ${JAMODE_GENERATED_DIR})
target_compile_features(jamode_reader PUBLIC cxx_std_17)
target_link_libraries(jamode_reader PUBLIC Eigen3::Eigen hdf5::hdf5)

add_executable(fuzz_packing_reader fuzz_packing_reader.cpp)
target_compile_options(fuzz_packing_reader PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_packing_reader PRIVATE jamode_reader)
target_link_options(fuzz_packing_reader PRIVATE -fsanitize=fuzzer,${sanitizers})

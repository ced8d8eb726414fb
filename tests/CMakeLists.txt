find_package(Catch2 2.13 REQUIRED CONFIG)
include(Catch)

# One test executable, files laid out like the modules.
file(GLOB_RECURSE JAMODE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# tests/parallel/ needs MPI and its launcher: a test executable of its own;
# tests/fuzz/ is built with clang in a sub-build (below).
list(FILTER JAMODE_TEST_SOURCES EXCLUDE REGEX "/(parallel|fuzz)/[^/]+\\.cpp$")
add_executable(jamode_tests ${JAMODE_TEST_SOURCES})
target_link_libraries(jamode_tests PRIVATE jamode_lib jamode_warnings Catch2::Catch2 hdf5::hdf5)
target_include_directories(jamode_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(jamode_tests PRIVATE
  JAMODE_BINARY="$<TARGET_FILE:jamode>"
  JAMODE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  JAMODE_FUZZ_FINDINGS="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/findings")
add_dependencies(jamode_tests jamode)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# The [mpi] tests run jamode-mpi under the MPI launcher found with it; without
# it they report themselves skipped (tests/cli/test_mpi.cpp).
if(TARGET jamode-mpi)
  target_compile_definitions(jamode_tests PRIVATE
    JAMODE_MPI_BINARY="$<TARGET_FILE:jamode-mpi>"
    JAMODE_MPIEXEC="${MPIEXEC_EXECUTABLE} ${JAMODE_MPIEXEC_PREFLAGS}")
  add_dependencies(jamode_tests jamode-mpi)
endif()

# [slow] tests are left to the validation commands. Under the sanitizers,
# LeakSanitizer reads the suppressions of tests/lsan.supp (leaks inside
# uninstrumented libraries, each explained there); the jamode processes the
# CLI tests start, and the ranks mpiexec starts, inherit the setting. The MPI
# tests unwind every allocation's stack in full (fast_unwind_on_malloc=0,
# appended to ASAN_OPTIONS: ASan reads its unwinder flags from there only):
# Open MPI's libraries have no frame pointers, and only the full stack reaches
# the MPI_Init_thread frame that their suppression names.
set(jamode_lsan "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
set(jamode_asan_mpi "ASAN_OPTIONS=string_append::fast_unwind_on_malloc=0")
if(JAMODE_SANITIZE)
  catch_discover_tests(jamode_tests TEST_SPEC "~[slow]~[mpi]" PROPERTIES ENVIRONMENT "${jamode_lsan}")
  catch_discover_tests(jamode_tests TEST_SPEC "[mpi]~[slow]"
    PROPERTIES LABELS mpi TIMEOUT 300 SKIP_REGULAR_EXPRESSION "jamode-mpi.not.built"
               ENVIRONMENT "${jamode_lsan}" ENVIRONMENT_MODIFICATION "${jamode_asan_mpi}")
else()
  catch_discover_tests(jamode_tests TEST_SPEC "~[slow]~[mpi]")
  catch_discover_tests(jamode_tests TEST_SPEC "[mpi]~[slow]"
    PROPERTIES LABELS mpi TIMEOUT 300 SKIP_REGULAR_EXPRESSION "jamode-mpi.not.built")
endif()

# The MPI distributor on synthetic tasks, on 3 ranks (2 cores suffice: the
# ranks mostly wait). Open MPI refuses to start as root unless told, as in
# containers and CI; the variables are ignored otherwise.
if(TARGET jamode_mpi)
  add_executable(jamode_mpi_tests parallel/test_mpi_ensemble.cpp)
  target_link_libraries(jamode_mpi_tests PRIVATE jamode_mpi jamode_warnings Catch2::Catch2)
  add_test(NAME parallel.mpi_ensemble
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${JAMODE_MPIEXEC_PREFLAGS}
                   ${MPIEXEC_PREFLAGS} $<TARGET_FILE:jamode_mpi_tests> ${MPIEXEC_POSTFLAGS})
  set_tests_properties(parallel.mpi_ensemble PROPERTIES
    TIMEOUT 120 LABELS mpi
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;${jamode_lsan}")
  if(JAMODE_SANITIZE)
    set_tests_properties(parallel.mpi_ensemble PROPERTIES ENVIRONMENT_MODIFICATION "${jamode_asan_mpi}")
  endif()
endif()

# The fuzz target of the packing reader (tests/fuzz/, option JAMODE_FUZZ):
# clang configures and builds tests/fuzz as a project of its own when this
# build is built, and fuzz.packing_reader runs it for JAMODE_FUZZ_SECONDS on
# seeds the built jamode writes (tests/fuzz/run_fuzz.sh). It passes only if
# libFuzzer finds nothing.
if(NOT JAMODE_FUZZ MATCHES "^(AUTO|ON|OFF)$")
  message(FATAL_ERROR "JAMODE_FUZZ must be AUTO, ON or OFF (got '${JAMODE_FUZZ}')")
endif()
set(JAMODE_FUZZ_SECONDS 45 CACHE STRING "Seconds fuzz.packing_reader fuzzes for")
if(NOT JAMODE_FUZZ STREQUAL "OFF")
  find_program(JAMODE_FUZZ_CXX NAMES clang++ clang++-14 DOC "clang++ for the fuzz target (JAMODE_FUZZ)")
  set(fuzz_usable FALSE)
  if(JAMODE_FUZZ_CXX AND JAMODE_FUZZ_CXX_CHECKED STREQUAL JAMODE_FUZZ_CXX)
    set(fuzz_usable TRUE)
  elseif(JAMODE_FUZZ_CXX)
    # Linking is the test: Debian's clang without libclang-rt-dev compiles
    # -fsanitize=fuzzer but has no runtime to link. Only a success is
    # cached, so installing the runtime is noticed at the next configure.
    set(probe_dir ${CMAKE_CURRENT_BINARY_DIR}/fuzz-probe)
    file(WRITE ${probe_dir}/probe.cpp
      "#include <cstddef>\n#include <cstdint>\n"
      "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
    execute_process(COMMAND ${JAMODE_FUZZ_CXX} -fsanitize=fuzzer,address,undefined probe.cpp -o probe
                    WORKING_DIRECTORY ${probe_dir} RESULT_VARIABLE probe_status
                    OUTPUT_QUIET ERROR_QUIET)
    if(probe_status EQUAL 0)
      set(fuzz_usable TRUE)
      set(JAMODE_FUZZ_CXX_CHECKED ${JAMODE_FUZZ_CXX} CACHE INTERNAL "clang++ that links libFuzzer")
    endif()
  endif()
  if(fuzz_usable)
    # The C compiler of the same clang (FindHDF5 needs the C language).
    get_filename_component(fuzz_cxx_dir ${JAMODE_FUZZ_CXX} DIRECTORY)
    get_filename_component(fuzz_cxx_name ${JAMODE_FUZZ_CXX} NAME)
    string(REPLACE "clang++" "clang" fuzz_cc_name ${fuzz_cxx_name})
    include(ExternalProject)
    ExternalProject_Add(jamode_fuzz
      SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fuzz
      BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR}/fuzz
      CMAKE_ARGS -DCMAKE_CXX_COMPILER=${JAMODE_FUZZ_CXX}
                 -DCMAKE_C_COMPILER=${fuzz_cxx_dir}/${fuzz_cc_name}
                 -DCMAKE_BUILD_TYPE=RelWithDebInfo
                 -DJAMODE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DJAMODE_GENERATED_DIR=${PROJECT_BINARY_DIR}/generated
      BUILD_ALWAYS TRUE  # its own build decides what is out of date
      INSTALL_COMMAND "")
    add_test(NAME fuzz.packing_reader
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh $<TARGET_FILE:jamode>
                     ${CMAKE_CURRENT_BINARY_DIR}/fuzz/fuzz_packing_reader
                     ${CMAKE_CURRENT_BINARY_DIR}/fuzz-run ${JAMODE_FUZZ_SECONDS})
    # HDF5 leaks inside itself on some damaged files (tests/lsan.supp);
    # libFuzzer's leak check would report that as a finding.
    math(EXPR fuzz_timeout "${JAMODE_FUZZ_SECONDS} + 120")
    set_tests_properties(fuzz.packing_reader PROPERTIES
      LABELS fuzz TIMEOUT ${fuzz_timeout}
      ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
    message(STATUS "fuzz target: built with ${JAMODE_FUZZ_CXX} (test fuzz.packing_reader, ${JAMODE_FUZZ_SECONDS} s)")
  elseif(JAMODE_FUZZ STREQUAL "ON")
    message(FATAL_ERROR "JAMODE_FUZZ=ON, but no clang++ that links -fsanitize=fuzzer,address,undefined "
                        "was found (Debian: clang and libclang-rt-dev, which scripts/install-deps.sh "
                        "installs; or set JAMODE_FUZZ_CXX)")
  else()
    message(STATUS "clang++ with libFuzzer not found: the fuzz target is not built (JAMODE_FUZZ=AUTO)")
  endif()
endif()

# Smoke test of a validation command (validate/wp_events.cpp): the quick run of
# the two-disk event work-precision study must finish with exit code 0 within
# seconds. It checks that the study runs, not its figures. (Here rather than in
# validate/, whose directory is added before enable_testing().)
if(TARGET wp_events)
  add_test(NAME validate.wp_events_quick COMMAND wp_events --quick)
  set_tests_properties(validate.wp_events_quick PROPERTIES TIMEOUT 30 LABELS validate)
endif()

# The same for the failure and stability atlas (validate/failure_atlas.cpp):
# its quick run must exit 0, which it does only if the claims it checks on
# the way (Verlet diverges above its computed limit and converges below it,
# erk-bdf reaches the strict rule where ERK stalls, ...) held.
if(TARGET failure_atlas)
  add_test(NAME validate.failure_atlas_quick COMMAND failure_atlas --quick)
  set_tests_properties(validate.failure_atlas_quick PROPERTIES TIMEOUT 60 LABELS validate)
endif()

# Smoke runs of the ensemble studies driven by Python (validate/
# false_jamming.py, validate/nullspace_scaling.py, validate/paper_figures.py):
# one N = 16 packing per rule or protocol at a coarse dphi (and dgamma),
# through jamode, certification, protocols A and B, `jamode analyze`,
# `compare` and `nullspace`, the tables and the figures. They need Debian's
# Python with numpy, h5py and matplotlib (scripts/install-deps.sh), and are
# left out without it.
if(EXISTS /usr/bin/python3)
  foreach(study false_jamming nullspace_scaling paper_figures)
    # A fresh work directory each time, so the ensembles run rather than resume.
    add_test(NAME validate.${study}_smoke_clean
             COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/${study}_smoke)
    set_tests_properties(validate.${study}_smoke_clean PROPERTIES
      FIXTURES_SETUP ${study}_smoke LABELS validate)
    add_test(NAME validate.${study}_smoke
             COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validate/${study}.py
                     $<TARGET_FILE:jamode> ${CMAKE_CURRENT_BINARY_DIR}/${study}_smoke/work
                     ${CMAKE_CURRENT_BINARY_DIR}/${study}_smoke/out --scale smoke)
    # paper_figures' smoke run took over 120 s (its CJ run 28 s, SJ 37 s) with
    # four other jobs on the 2-core machine; the limit leaves room for load.
    set_tests_properties(validate.${study}_smoke PROPERTIES
      TIMEOUT 300 LABELS validate FIXTURES_REQUIRED ${study}_smoke
      FIXTURES_SETUP ${study}_report)
    # The study ran jamode in its work folder with relative names: its files
    # (committed at the full scales) hold no path of this machine.
    add_test(NAME validate.${study}_smoke_no_paths
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/check_no_machine_paths.py
                     ${CMAKE_CURRENT_BINARY_DIR}/${study}_smoke/work
                     ${CMAKE_CURRENT_BINARY_DIR}/${study}_smoke/out)
    set_tests_properties(validate.${study}_smoke_no_paths PROPERTIES
      TIMEOUT 60 LABELS validate FIXTURES_REQUIRED ${study}_report)
  endforeach()
  # paper_figures carries an earlier report's analysis forward: from the smoke
  # report alone, with no ensemble file in its work folder, it must draw the
  # same figure tables and mark the ensembles carried; with --no-carry it must
  # refuse (nothing to analyse).
  set(pfs ${CMAKE_CURRENT_BINARY_DIR}/paper_figures_smoke)
  set(pf ${PROJECT_SOURCE_DIR}/validate/paper_figures.py)
  add_test(NAME validate.paper_figures_smoke_carry
           COMMAND /bin/sh -c "rm -rf '${pfs}/carry' && mkdir -p '${pfs}/carry/work' && \
cp -r '${pfs}/out' '${pfs}/carry/out' && \
/usr/bin/python3 '${pf}' '$<TARGET_FILE:jamode>' '${pfs}/carry/work' '${pfs}/carry/out' \
  --scale smoke --report-only && \
for f in fig2_z_phi.csv fig3_gamma_J.csv fig4_sigma_hat_xy.csv fig4_fits.csv \
  fig5_sigma_mean.csv fig2_isostatic_margin.csv; do cmp '${pfs}/out/'$f '${pfs}/carry/out/'$f || exit 1; done && \
grep -q 'carried from an earlier report' '${pfs}/carry/out/timings.csv' && \
grep -q '^Carried from an earlier' '${pfs}/carry/out/paper_vs_jamode.md' && \
! /usr/bin/python3 '${pf}' '$<TARGET_FILE:jamode>' '${pfs}/carry/work' '${pfs}/carry/out' \
  --scale smoke --report-only --no-carry")
  set_tests_properties(validate.paper_figures_smoke_carry PROPERTIES
    TIMEOUT 120 LABELS validate FIXTURES_REQUIRED paper_figures_report)
  # The carry-forward's rules on synthetic analyses (no jamode run).
  add_test(NAME validate.paper_figures_carry_unit
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/test_paper_figures_carry.py)
  set_tests_properties(validate.paper_figures_carry_unit PROPERTIES TIMEOUT 60 LABELS validate)
endif()

# validate/fire_vs_default.py on two N = 16 compression ensembles of two seeds
# at a coarse dphi, one by the default and one by FIRE, made by the fixture.
if(EXISTS /usr/bin/python3)
  set(fvd ${CMAKE_CURRENT_BINARY_DIR}/fire_vs_default_smoke)
  add_test(NAME validate.fire_vs_default_smoke_runs
           COMMAND /bin/sh -c "rm -rf '${fvd}' && mkdir -p '${fvd}/default' '${fvd}/fire' && \
'$<TARGET_FILE:jamode>' --protocol compress --quiet --N 16 --mu 0.1 --count 2 --dphi 1e-3 \
  --out '${fvd}/default/cj16_mu0.1_strict.h5' && \
'$<TARGET_FILE:jamode>' --protocol compress --quiet --N 16 --mu 0.1 --count 2 --dphi 1e-3 \
  --integrator fire --out '${fvd}/fire/fire_cj16_mu0.1_strict.h5'")
  set_tests_properties(validate.fire_vs_default_smoke_runs PROPERTIES
    FIXTURES_SETUP fire_vs_default_smoke TIMEOUT 300 LABELS validate)
  add_test(NAME validate.fire_vs_default_smoke
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validate/fire_vs_default.py
                   $<TARGET_FILE:jamode> ${fvd}/fire ${fvd}/out ${fvd}/default)
  set_tests_properties(validate.fire_vs_default_smoke PROPERTIES
    FIXTURES_REQUIRED fire_vs_default_smoke TIMEOUT 120 LABELS validate
    FAIL_REGULAR_EXPRESSION "phi_J n/a")  # a mean it could not read
endif()

# validate/step_rule.py at its smoke scale: two N = 16 FIRE compressions at
# mu = 1 under SPEC's step rule and under --regrow-step, the table and figure.
if(EXISTS /usr/bin/python3)
  set(srs ${CMAKE_CURRENT_BINARY_DIR}/step_rule_smoke)
  add_test(NAME validate.step_rule_smoke
           COMMAND /bin/sh -c "rm -rf '${srs}' && /usr/bin/python3 \
'${PROJECT_SOURCE_DIR}/validate/step_rule.py' '$<TARGET_FILE:jamode>' '${srs}/work' '${srs}/out' \
  --scale smoke && grep -q '^regrow: 2 jammed of 2' '${srs}/out/step_rule_N16_mu1.md'")
  set_tests_properties(validate.step_rule_smoke PROPERTIES TIMEOUT 120 LABELS validate)
endif()

# The same for the integrator cross-check (validate/cross_check.cpp): its quick
# run exits 0 only if the fitted orders lie in their stated bands (velocity
# Verlet second order on the segments without mode changes and on the
# frictionless collision, first order on the collision that creates a
# sticking contact; the inertial trajectory O(m) from the overdamped one).
if(TARGET cross_check)
  add_test(NAME validate.cross_check_quick COMMAND cross_check --quick)
  set_tests_properties(validate.cross_check_quick PROPERTIES TIMEOUT 30 LABELS validate)
endif()

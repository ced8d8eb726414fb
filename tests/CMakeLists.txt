find_package(Catch2 2.13 REQUIRED CONFIG)
include(Catch)

# One test executable, files laid out like the modules.
file(GLOB_RECURSE JAMODE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(jamode_tests ${JAMODE_TEST_SOURCES})
target_link_libraries(jamode_tests PRIVATE jamode_lib jamode_warnings Catch2::Catch2 hdf5::hdf5)
target_include_directories(jamode_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(jamode_tests PRIVATE
  JAMODE_BINARY="$<TARGET_FILE:jamode>"
  JAMODE_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(jamode_tests jamode)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# [slow] tests are left to the validation commands.
catch_discover_tests(jamode_tests TEST_SPEC "~[slow]")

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

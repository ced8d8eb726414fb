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

# [slow] tests are left to the validation commands. Under the sanitizers,
# LeakSanitizer reads the suppressions of tests/lsan.supp (leaks inside
# uninstrumented libraries, each explained there); the jamode processes the
# CLI tests start inherit the setting.
if(JAMODE_SANITIZE)
  catch_discover_tests(jamode_tests TEST_SPEC "~[slow]" PROPERTIES ENVIRONMENT
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
else()
  catch_discover_tests(jamode_tests TEST_SPEC "~[slow]")
endif()

# Smoke test of a validation command (validate/wp_events.cpp): the quick run of
# the two-disk event work-precision study must finish with exit code 0 within
# seconds. It checks that the study runs, not its figures. (Here rather than in
# validate/, whose directory is added before enable_testing().)
if(TARGET wp_events)
  add_test(NAME validate.wp_events_quick COMMAND wp_events --quick)
  set_tests_properties(validate.wp_events_quick PROPERTIES TIMEOUT 30 LABELS validate)
endif()

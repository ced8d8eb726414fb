# Accuracy and speed studies: programs that print figures (not tests).
# tests/CMakeLists.txt runs `wp_events --quick`, `failure_atlas --quick` and
# `cross_check --quick` as smoke tests.
foreach(study bench_rhs bench_relax bench_protocol tolerance_study wp_events failure_atlas
        cross_check)
  add_executable(${study} ${study}.cpp)
  target_link_libraries(${study} PRIVATE jamode_lib jamode_warnings)
endforeach()

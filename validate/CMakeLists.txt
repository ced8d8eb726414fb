# Accuracy and speed studies: programs that print figures (not tests).
# tests/CMakeLists.txt runs `wp_events --quick` and `failure_atlas --quick` as
# smoke tests.
foreach(study bench_rhs bench_relax bench_protocol tolerance_study wp_events failure_atlas)
  add_executable(${study} ${study}.cpp)
  target_link_libraries(${study} PRIVATE jamode_lib jamode_warnings)
endforeach()

# Accuracy and speed studies: programs that print figures (not tests).
foreach(study bench_rhs bench_relax bench_protocol tolerance_study)
  add_executable(${study} ${study}.cpp)
  target_link_libraries(${study} PRIVATE jamode_lib jamode_warnings)
endforeach()

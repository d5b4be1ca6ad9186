# Long-running programs that are not part of the default test run.
add_executable(imfphd_long_run long_run.cpp)
target_link_libraries(imfphd_long_run PRIVATE imfphd imfphd_warnings)

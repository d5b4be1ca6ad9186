find_package(benchmark REQUIRED)
file(GLOB IMFPHD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
add_executable(imfphd_bench ${IMFPHD_BENCH_SOURCES})
target_link_libraries(imfphd_bench PRIVATE imfphd benchmark::benchmark benchmark::benchmark_main imfphd_warnings imfphd_codegen)

# libFuzzer targets (clang only): configure a separate build with
#   cmake -S . -B build/fuzz -G Ninja -DIMFPHD_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ \
#         -DIMFPHD_BUILD_APPS=OFF -DIMFPHD_BUILD_TESTS=OFF -DIMFPHD_BUILD_BENCH=OFF
# and run them with fuzz/run_fuzzers.sh SECONDS. The library itself is instrumented too (coverage
# guidance and ASan/UBSan inside the readers and filters), with -fsanitize=fuzzer-no-link.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IMFPHD_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
endif()

set(IMFPHD_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
target_compile_options(imfphd PRIVATE ${IMFPHD_FUZZ_FLAGS})
target_link_options(imfphd INTERFACE -fsanitize=address,undefined)

foreach(name csv scenario_toml filter_scan)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                         -fno-omit-frame-pointer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE imfphd imfphd_warnings imfphd_codegen)
endforeach()

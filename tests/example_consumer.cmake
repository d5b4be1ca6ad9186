# Installs the freshly built library into a scratch prefix, then configures, builds and runs the
# outside project in examples/consumer against it with find_package(imfphd): track_paper, then
# track_own_data on files the installed command line writes (a scenario file and one simulated
# run) with the noise fitted to tests/data/paper_noise_samples.csv, its estimates scored by
# `imfphd eval`.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed")
endif()
execute_process(COMMAND ${WORK_DIR}/build/track_paper RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed")
endif()

# The same consumer compiled for AVX2 (x86-64-v3) where this machine runs it: Eigen's alignment
# then differs from the library's unless the package pins it, and freeing an estimate the library
# allocated crashed.
file(READ /proc/cpuinfo cpuinfo LIMIT 65536)
if(cpuinfo MATCHES "[ \t]avx2[ \t\n]")
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/build_avx2
                          -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release
                          -DCMAKE_CXX_FLAGS=-march=x86-64-v3
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "configuring the AVX2 consumer failed")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build_avx2 --target track_paper RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "building the AVX2 consumer failed")
  endif()
  execute_process(COMMAND ${WORK_DIR}/build_avx2/track_paper RESULT_VARIABLE rc OUTPUT_VARIABLE avx2_out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the consumer built for AVX2 failed (${rc})")
  endif()
  if(NOT avx2_out STREQUAL out)
    message(FATAL_ERROR "the AVX2 consumer printed\n${avx2_out}\nwhere the baseline one printed\n${out}")
  endif()
else()
  message(STATUS "no AVX2 on this machine: the AVX2 consumer is not run")
endif()

# track_own_data: the recorded data of a user, here one simulated run of the paper's world.
set(cli ${WORK_DIR}/prefix/bin/imfphd)
set(data ${WORK_DIR}/own_data)
file(MAKE_DIRECTORY ${data})
execute_process(COMMAND ${cli} scenario show paper OUTPUT_FILE ${data}/world.toml RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "imfphd scenario show failed")
endif()
execute_process(COMMAND ${cli} simulate --scenario ${data}/world.toml --seed 11 --out ${data}/run
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "imfphd simulate failed")
endif()
execute_process(COMMAND ${WORK_DIR}/build/track_own_data ${data}/world.toml ${data}/run/meas.csv ${data}/est.csv
                        ${SOURCE_DIR}/tests/data/paper_noise_samples.csv
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "track_own_data failed")
endif()
if(NOT out MATCHES "noise: 2 components fitted")
  message(FATAL_ERROR "track_own_data did not fit the two noise components of the samples")
endif()
execute_process(COMMAND ${cli} eval --truth ${data}/run/truth.csv --est ${data}/est.csv --scenario ${data}/world.toml
                RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "imfphd eval of track_own_data's estimates failed")
endif()
# IMF-GM-PHD on the paper's world scores a mean OSPA of about 5 (c = 20): a wrong noise or a
# garbled file scores near the cut-off.
if(NOT out MATCHES "mean OSPA +([0-9]+(\\.[0-9]+)?) ")  # a nan does not match
  message(FATAL_ERROR "no mean OSPA in imfphd eval's output")
endif()
if(CMAKE_MATCH_1 GREATER_EQUAL 12)
  message(FATAL_ERROR "track_own_data's estimates score a mean OSPA of ${CMAKE_MATCH_1}")
endif()
# A malformed input is named, and the example fails.
file(WRITE ${data}/bad.csv "k,x,y\n1,2\n")
execute_process(COMMAND ${WORK_DIR}/build/track_own_data ${data}/world.toml ${data}/bad.csv ${data}/est2.csv
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "bad.csv:2")
  message(FATAL_ERROR "track_own_data accepted a malformed measurement file: ${err}")
endif()

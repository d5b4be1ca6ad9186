find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is part of one test binary (one link on a 2-core machine).
file(GLOB IMFPHD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(imfphd_tests ${IMFPHD_TEST_SOURCES})
target_link_libraries(imfphd_tests PRIVATE imfphd GTest::gtest GTest::gtest_main imfphd_warnings imfphd_codegen)
if(TARGET imfphd_cli)
  target_link_libraries(imfphd_tests PRIVATE imfphd_cli)
  target_compile_definitions(imfphd_tests PRIVATE IMFPHD_CLI_PATH="$<TARGET_FILE:imfphd_app>"
                             IMFPHD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(imfphd_tests imfphd_app)
endif()
target_compile_definitions(imfphd_tests PRIVATE IMFPHD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(imfphd_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The outside consumer in examples/ is configured against an installed copy of the library.
if(TARGET imfphd_cli AND NOT IMFPHD_SANITIZE)
  add_test(NAME ExampleConsumerBuildsAgainstInstalledPackage
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/example_consumer
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/example_consumer.cmake)
  set_tests_properties(ExampleConsumerBuildsAgainstInstalledPackage PROPERTIES TIMEOUT 600)
endif()

# Every public header, compiled for wider vector units than the default build's: Eigen aligns
# its fixed-size types to 32 bytes with AVX and 64 with AVX-512, which changes the layouts the
# headers assert (a user embedding the library with -march=native compiles these). The fixed-size
# engine and reducer are instantiated whole, so their SSE2 paths are compiled there too.
# The release build compiles them; the sanitizer build skips the check (it changes no layout).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND NOT IMFPHD_SANITIZE)
  include(CheckCXXCompilerFlag)
  file(GLOB_RECURSE IMFPHD_PUBLIC_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/imfphd/*.hpp)
  set(IMFPHD_EVERY_HEADER "")
  foreach(header IN LISTS IMFPHD_PUBLIC_HEADERS)
    file(RELATIVE_PATH relative ${PROJECT_SOURCE_DIR}/include ${header})
    string(APPEND IMFPHD_EVERY_HEADER "#include \"${relative}\"\n")
  endforeach()
  string(APPEND IMFPHD_EVERY_HEADER "template class imfphd::GmPhdEngine<4, 2>;\n"
                                    "template class imfphd::MixtureReducer<4>;\n")
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/every_public_header.cpp CONTENT "${IMFPHD_EVERY_HEADER}")
  foreach(level 3 4)
    check_cxx_compiler_flag(-march=x86-64-v${level} IMFPHD_COMPILER_HAS_X86_64_V${level})
    if(IMFPHD_COMPILER_HAS_X86_64_V${level})
      add_library(imfphd_headers_x86_64_v${level} OBJECT ${CMAKE_CURRENT_BINARY_DIR}/every_public_header.cpp)
      # GCC 12 warns of an uninitialised variable inside its own avx512fintrin.h (a false
      # positive: "may be used" at -O3, "is used" in the sanitizer build).
      target_compile_options(imfphd_headers_x86_64_v${level} PRIVATE -march=x86-64-v${level}
                             $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized -Wno-uninitialized>)
      target_link_libraries(imfphd_headers_x86_64_v${level} PRIVATE imfphd imfphd_warnings imfphd_codegen)
      add_dependencies(imfphd_tests imfphd_headers_x86_64_v${level})
    endif()
  endforeach()
endif()

# The folder rules of docs/ARCHITECTURE.md, checked over the #include lines.
add_test(NAME LayersFollowTheFolderRules COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layers.sh ${PROJECT_SOURCE_DIR})

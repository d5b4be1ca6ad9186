find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/test_*.cpp is part of one test binary (one link on a 2-core machine).
file(GLOB IMFPHD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(imfphd_tests ${IMFPHD_TEST_SOURCES})
target_link_libraries(imfphd_tests PRIVATE imfphd GTest::gtest GTest::gtest_main imfphd_warnings)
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

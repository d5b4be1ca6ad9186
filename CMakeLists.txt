cmake_minimum_required(VERSION 3.25)
project(imfphd VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Multi-target tracking under non-Gaussian noise: IMF-GM-PHD and baselines")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(IMFPHD_WERROR "Treat warnings as errors" OFF)
option(IMFPHD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IMFPHD_BUILD_TESTS "Build the test suite" ON)
option(IMFPHD_BUILD_BENCH "Build the Google Benchmarks" ON)
option(IMFPHD_BUILD_APPS "Build the imfphd command line" ON)
option(IMFPHD_FUZZ "Build libFuzzer targets (clang only)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
# toml++ is used header-only (its Debian package also ships a shared library we do not link),
# so it is a build dependency only, not one of the installed package's.
find_path(TOMLPP_INCLUDE_DIR toml++/toml.h REQUIRED)

add_library(imfphd_warnings INTERFACE)
target_compile_options(imfphd_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion $<$<BOOL:${IMFPHD_WERROR}>:-Werror>
                       # GCC 12 reports -Wrestrict inside libstdc++'s std::string at -O3 (a known false positive).
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
# How the project's own code is compiled, beyond the warnings. Neither option changes a computed
# value (outputs are byte-identical): the math functions need not set errno, so std::sqrt is one
# instruction with no call behind it for a negative argument, and no floating-point operation is
# taken to trap, so a comparison can become a select. Not passed on to consumers.
add_library(imfphd_codegen INTERFACE)
target_compile_options(imfphd_codegen INTERFACE -fno-math-errno -fno-trapping-math)
if(IMFPHD_SANITIZE)
  # GCC's -Wmaybe-uninitialized misfires on instrumented libstdc++ code (std::regex's std::function
  # at -O1); the release build keeps the warning.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
                      $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  add_link_options(-fsanitize=address,undefined)
endif()
# The checking builds (sanitizers, fuzzers) compile without the hot kernels' forced inlining
# (IMFPHD_FLATTEN): instrumented and flattened, one test file took 17 minutes to compile.
if(IMFPHD_SANITIZE OR IMFPHD_FUZZ)
  add_compile_definitions(IMFPHD_NO_FLATTEN)
endif()

# Library: every source under src/ belongs to it.
file(GLOB_RECURSE IMFPHD_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(imfphd ${IMFPHD_SOURCES})
add_library(imfphd::imfphd ALIAS imfphd)
target_include_directories(imfphd PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(imfphd PUBLIC Eigen3::Eigen Threads::Threads
                      PRIVATE $<BUILD_INTERFACE:imfphd_warnings> $<BUILD_INTERFACE:imfphd_codegen>)
# The library and every program built on it agree on Eigen's memory, whatever vector units each
# is compiled for and whether it runs under AddressSanitizer: by default Eigen aligns its types
# to 32 bytes with AVX and 64 with AVX-512, and takes its heap blocks from plain malloc in an SSE
# build but from its own aligned allocator (an offset stored before the block) with AVX or ASan.
# So a consumer built with -march=native freed the library's blocks the other way, and crashed.
# Types aligned to at most 16 bytes and every block from Eigen's own allocator (which frees
# correctly whatever alignment allocated it) make the two builds compatible.
target_compile_definitions(imfphd PUBLIC EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=0)
target_include_directories(imfphd SYSTEM PRIVATE ${TOMLPP_INCLUDE_DIR})
set_target_properties(imfphd PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME imfphd)

if(IMFPHD_BUILD_APPS)
  find_package(CLI11 CONFIG REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  file(GLOB_RECURSE IMFPHD_APP_LIB_SOURCES CONFIGURE_DEPENDS apps/lib/*.cpp)
  add_library(imfphd_cli STATIC ${IMFPHD_APP_LIB_SOURCES})
  target_include_directories(imfphd_cli PUBLIC apps/lib)
  target_link_libraries(imfphd_cli PUBLIC imfphd CLI11::CLI11 nlohmann_json::nlohmann_json
                        PRIVATE imfphd_warnings imfphd_codegen)
  add_executable(imfphd_app apps/main.cpp)
  set_target_properties(imfphd_app PROPERTIES OUTPUT_NAME imfphd)
  target_link_libraries(imfphd_app PRIVATE imfphd_cli imfphd_warnings imfphd_codegen)
  # A shared libimfphd is found next to the installed command, wherever the prefix is moved.
  set_target_properties(imfphd_app PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS imfphd_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

install(TARGETS imfphd EXPORT imfphdTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
# The installed API: imfphd/imfphd.hpp and the headers it includes, directly or not. The engine's
# internals (gm_engine, gating, reduction, grid index, thread pool, ...) are not installed, so they
# can change without breaking a user's build; the example consumer's test builds against this set.
set(IMFPHD_INSTALLED_HEADERS
    include/imfphd/core/compact_vector.hpp
    include/imfphd/core/error.hpp
    include/imfphd/core/estimate.hpp
    include/imfphd/core/truth.hpp
    include/imfphd/core/types.hpp
    include/imfphd/experiment/monte_carlo.hpp
    include/imfphd/experiment/sweep.hpp
    include/imfphd/filters/filter_kind.hpp
    include/imfphd/filters/phd_filter.hpp
    include/imfphd/filters/smc_phd.hpp
    include/imfphd/gaussian/gaussian.hpp
    include/imfphd/gaussian/gaussian_mixture.hpp
    include/imfphd/gaussian/gm_component.hpp
    include/imfphd/gaussian/kalman.hpp
    include/imfphd/gaussian/random.hpp
    include/imfphd/imfphd.hpp
    include/imfphd/io/estimates_csv.hpp
    include/imfphd/io/measurements_csv.hpp
    include/imfphd/io/samples_csv.hpp
    include/imfphd/io/scenario_edit.hpp
    include/imfphd/io/scenario_toml.hpp
    include/imfphd/io/truth_csv.hpp
    include/imfphd/metrics/gospa.hpp
    include/imfphd/metrics/ospa.hpp
    include/imfphd/metrics/run_metrics.hpp
    include/imfphd/models/birth_model.hpp
    include/imfphd/models/clutter_model.hpp
    include/imfphd/models/filter_parameters.hpp
    include/imfphd/models/measurement_model.hpp
    include/imfphd/models/motion_model.hpp
    include/imfphd/models/region.hpp
    include/imfphd/models/tracking_model.hpp
    include/imfphd/noise/filter_noise.hpp
    include/imfphd/noise/mixture_fit.hpp
    include/imfphd/sim/scenario.hpp
    include/imfphd/sim/simulate.hpp)
foreach(header IN LISTS IMFPHD_INSTALLED_HEADERS)
  get_filename_component(folder ${header} DIRECTORY)
  string(REGEX REPLACE "^include/" "" folder ${folder})
  install(FILES ${header} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/${folder})
endforeach()
install(EXPORT imfphdTargets NAMESPACE imfphd:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imfphd)
configure_package_config_file(cmake/imfphdConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/imfphdConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imfphd)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/imfphdConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imfphdConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/imfphdConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imfphd)

if(IMFPHD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IMFPHD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(IMFPHD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(IMFPHD_BUILD_BENCH)
  add_subdirectory(tools)  # tools/long_run: long programs, not in the default test run
endif()

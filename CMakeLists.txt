cmake_minimum_required(VERSION 3.18)
project(sidetrack VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SIDETRACK_WERROR "Treat warnings as errors" OFF)
option(SIDETRACK_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SIDETRACK_TESTS "Build the tests" ON)
option(SIDETRACK_MPI "Distribute `sidetrack pareto` over MPI ranks when MPI is found" ON)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
find_package(SUNDIALS 6 REQUIRED CONFIG)
find_package(NLopt 2.7 REQUIRED CONFIG)
find_package(Threads REQUIRED)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)

# Results must not depend on FMA contraction (reproducibility across builds).
set(SIDETRACK_WARNINGS -Wall -Wextra -Wshadow -Wconversion -ffp-contract=off)
if(SIDETRACK_WERROR)
  list(APPEND SIDETRACK_WARNINGS -Werror)
endif()
if(SIDETRACK_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

set(SIDETRACK_LIB_SOURCES
  src/io/util.c
  src/io/units.c
  src/model/params.c
  src/io/problem.c
  src/model/model.c
  src/model/contact.c
  src/model/bit.c
  src/model/beam.c
  src/model/stages.c
  src/solve/integrate.c
  src/solve/observe.c
  src/solve/simulate.c
  src/model/window.c
  src/model/metrics.c
  src/study/study.c
  src/io/journal.c
  src/study/optimise.c
  src/study/batch.c
  src/study/pareto.c
  src/study/verify.c
  src/study/uq.c
  src/study/verify_uq.c
  src/study/calibrate.c
  src/io/output.c
  src/io/output_uq.c
  src/io/plot.c
  src/io/plot_uq.c
)

add_library(libsidetrack ${SIDETRACK_LIB_SOURCES})
set_target_properties(libsidetrack PROPERTIES OUTPUT_NAME sidetrack
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  PUBLIC_HEADER include/sidetrack.h POSITION_INDEPENDENT_CODE ON)
target_include_directories(libsidetrack PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Layers (README "The library"): model -> solve -> study, io beside them;
# internal.h (src/) is what the modules share and is not API.
set(SIDETRACK_PRIVATE_INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/src/model
  ${CMAKE_CURRENT_SOURCE_DIR}/src/solve)
target_include_directories(libsidetrack PRIVATE ${SIDETRACK_PRIVATE_INCLUDES})
target_compile_options(libsidetrack PRIVATE ${SIDETRACK_WARNINGS})
target_link_libraries(libsidetrack
  PRIVATE SUNDIALS::arkode_shared SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared
          PkgConfig::INIH PkgConfig::JANSSON PkgConfig::GSL PkgConfig::PLPLOT PkgConfig::SQLITE3 NLopt::nlopt
  PUBLIC m Threads::Threads)
add_library(sidetrack::sidetrack ALIAS libsidetrack)

# The CLI is a pure client of the public header. MPI lives only here: the
# library is rank-aware (sidetrack_pareto_options.rank/nranks), the CLI
# moves the records between ranks.
file(GLOB SIDETRACK_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/cli/*.c)
add_executable(sidetrack ${SIDETRACK_CLI_SOURCES})
target_compile_options(sidetrack PRIVATE ${SIDETRACK_WARNINGS})
target_link_libraries(sidetrack PRIVATE libsidetrack)
if(SIDETRACK_MPI)
  find_package(MPI COMPONENTS C)
  if(MPI_C_FOUND)
    target_compile_definitions(sidetrack PRIVATE SIDETRACK_HAVE_MPI=1)
    target_link_libraries(sidetrack PRIVATE MPI::MPI_C)
    message(STATUS "sidetrack pareto: MPI enabled (${MPI_C_LIBRARY_VERSION_STRING})")
  endif()
endif()

add_executable(bench_simulate bench/bench_simulate.c)
target_compile_options(bench_simulate PRIVATE ${SIDETRACK_WARNINGS})
target_include_directories(bench_simulate PRIVATE ${SIDETRACK_PRIVATE_INCLUDES})
target_link_libraries(bench_simulate PRIVATE libsidetrack)

# ---- install: library, header, CMake package config, pkg-config file
install(TARGETS libsidetrack sidetrack EXPORT sidetrackTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT sidetrackTargets NAMESPACE sidetrack::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sidetrack)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/sidetrackConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sidetrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sidetrack)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sidetrackConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sidetrackConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/sidetrackConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sidetrack)
configure_file(cmake/sidetrack.pc.in ${CMAKE_CURRENT_BINARY_DIR}/sidetrack.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sidetrack.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(SIDETRACK_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# libFuzzer targets (clang only): tests/fuzz, run by scripts/fuzz.sh.
option(SIDETRACK_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
if(SIDETRACK_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

cmake_minimum_required(VERSION 3.21)
project(aerialswing VERSION 0.1.0 LANGUAGES CXX)

option(AERIALSWING_BUILD_PYTHON "Build the nanobind extension aerialswing._core" OFF)
option(AERIALSWING_BUILD_TESTS "Build the C++ tests (ctest)" OFF)
option(AERIALSWING_SANITIZE "Build C++ tests with AddressSanitizer and UBSan" OFF)

# ---- The core: header-only maths, no Python, usable from plain C++ (and CUDA later) ----
add_library(aerialswing_core INTERFACE)
add_library(aerialswing::core ALIAS aerialswing_core)
target_include_directories(aerialswing_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(aerialswing_core INTERFACE cxx_std_17)
# No FMA contraction, for every user of the headers: the batch loops are compiled once per x86-64
# level (target_clones) and must give the scalar code's bits in every clone (the planner's
# statuses and the tests compare them bit for bit). GCC contracts a*b+c by default where the
# target has FMA (x86-64-v3 clones, -march=native): a Release build of the C++ tests then failed
# test_draw and test_solve_fixed.
target_compile_options(aerialswing_core INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang>:-ffp-contract=off>)
find_package(Threads REQUIRED)
target_link_libraries(aerialswing_core INTERFACE Threads::Threads)
set_target_properties(aerialswing_core PROPERTIES EXPORT_NAME core)

if(NOT SKBUILD)
  # A C++ user: `cmake --install` then find_package(aerialswing) -> aerialswing::core.
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY cpp/include/aerialswing DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS aerialswing_core EXPORT aerialswingTargets)
  install(EXPORT aerialswingTargets NAMESPACE aerialswing::
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aerialswing)
  configure_package_config_file(cmake/aerialswingConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/aerialswingConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aerialswing)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/aerialswingConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aerialswingConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/aerialswingConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/aerialswing)
endif()

# ---- Python extension (built by scikit-build-core) ----
if(AERIALSWING_BUILD_PYTHON OR SKBUILD)
  find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
  find_package(nanobind CONFIG REQUIRED)
  nanobind_add_module(_core NB_STATIC cpp/python/bindings.cpp cpp/python/bind_wholebody.cpp
                      cpp/python/bind_planning.cpp cpp/python/bind_ball.cpp)
  target_link_libraries(_core PRIVATE aerialswing::core)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(_core PRIVATE -O3 -ffp-contract=off)
    # no errno from sqrt, no FP-exception traps: lets the per-candidate loops vectorise (nothing
    # reads errno or the exception flags; the values are unchanged)
    set_source_files_properties(cpp/python/bind_planning.cpp PROPERTIES
                                COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
  endif()
  install(TARGETS _core LIBRARY DESTINATION aerialswing)
endif()

# ---- C++ tests ----
if(AERIALSWING_BUILD_TESTS)
  enable_testing()
  add_subdirectory(cpp/tests)
endif()

cmake_minimum_required(VERSION 3.25)
project(ibrflow VERSION 0.1.0 LANGUAGES C CXX)

# SPDX-License-Identifier: GPL-3.0-or-later

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(IBRFLOW_WERROR "Treat warnings as errors (CI)" OFF)
option(IBRFLOW_BUILD_TESTS "Build tests and benchmarks" ON)
option(IBRFLOW_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(IBRFLOW_BUILD_EDITOR "Build the ibrflow-editor desktop program (GLFW + Dear ImGui)" ON)

include(GNUInstallDirs)
# One layout for the build tree and the install tree, so the binary finds its
# plugins at ../lib/ibrflow/plugins in both.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(IBRFLOW_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/ibrflow/plugins)
set(IBRFLOW_PLUGIN_INSTALL_DIR lib/ibrflow/plugins)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../lib")

add_compile_options(-Wall -Wextra -Wpedantic)
# GCC 12 reports false -Wrestrict on std::string concatenation (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
  # ... and false -Wstringop-overflow, -Wstringop-overread and -Warray-bounds on the same
  # "literal" + std::string concatenations (GCC bugs 105651, 106199), which
  # the inlining order of a precompiled header brings out. Real
  # out-of-bounds accesses are the sanitizers' job (tests/fuzz).
  add_compile_options(-Wno-stringop-overflow -Wno-stringop-overread -Wno-array-bounds)
endif()
if(IBRFLOW_WERROR)
  add_compile_options(-Werror)
endif()

# Packages with a CMake config are found in CONFIG mode: CGAL's Find modules
# would otherwise shadow them (their configs name the imported targets we link).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(TBB 2021.8 REQUIRED CONFIG)
find_package(spdlog 1.10 REQUIRED CONFIG)
find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d quality ximgproc)
find_package(assimp 5.2 REQUIRED CONFIG)
find_package(Ceres 2.1 REQUIRED)  # Ceres::ceres (pose fitting)
find_package(Threads REQUIRED)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)  # SHA-256 of files (framework/src/hash.cpp)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)  # OpenGL::OpenGL, OpenGL::EGL (headless rendering)
find_package(Torch 1.13 REQUIRED CONFIG)  # torch (the CNN car detector, CPU)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MAXFLOW REQUIRED IMPORTED_TARGET maxflow)  # PkgConfig::MAXFLOW (alpha-expansion, nodes/depth_errors)
# CGAL last: its Find modules (FindEigen3, FindTBB, ...) would shadow the
# packages above. Header-only; CGAL::CGAL adds -frounding-math, so only the
# family that needs it links it, PRIVATE (nodes/mesh_semiconvex).
find_package(CGAL 5.5 REQUIRED)  # CGAL::CGAL
include(CGAL_Eigen3_support)     # CGAL::Eigen3_support (Garland-Heckbert simplification)

if(IBRFLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED CONFIG)
  find_package(benchmark 1.7 REQUIRED CONFIG)
  include(GoogleTest)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/framework/cmake)
include(IbrflowPlugin)
include(IbrflowNodeFamily)
include(IbrflowBuildSpeed)

add_subdirectory(framework)
add_subdirectory(nodes)
add_subdirectory(plugins)
if(IBRFLOW_BUILD_EDITOR)
  add_subdirectory(editor)
endif()
if(IBRFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()

include(IbrflowInstall)
ibrflow_tune_build()

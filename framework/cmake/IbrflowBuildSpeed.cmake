# Build time, which CI pays cold on 2 cores for every change:
#  - precompiled system headers, shared by every C++ target of the build;
#  - test executables' own sources at -O1 (IBRFLOW_TEST_OPT): what they
#    test is in the families' libraries, built at the build type's level;
#    their own code is set-up and checks, where -O3's time buys nothing.
#
# Precompiled headers.
# Why: nearly every translation unit parses nlohmann/json, spdlog, OpenCV's
# core and Eigen (and the tests gtest/gmock), a third to a half of its
# compile time at -O3. One precompiled header per compatible set of flags
# is built once and reused (REUSE_FROM), instead of one per target.
#
# GCC uses a .gch only when the flags that shape it match: position-
# independent code for libraries vs executables, the visibility preset, the
# defines the headers test. So there is one PCH per kind of target:
#   lib_hidden  static/shared/module libraries with hidden visibility (families, plugins)
#   lib         other libraries (the core library)
#   exe         executables (the CLI, the editor, benchmarks)
#   test        executables that link GoogleTest (adds gtest and gmock)
# Targets that link libtorch (its _GLIBCXX_USE_CXX11_ABI define) or CGAL
# (-frounding-math), directly or through a family, get none: GCC would
# refuse the .gch (an error under -Winvalid-pch, which ccache turns on).
# Any other target can opt out with the IBRFLOW_NO_PCH property.
#
# Sources still include what they use: the build without PCH
# (-DIBRFLOW_PCH=OFF) is the check.
option(IBRFLOW_PCH "Precompile the common system headers" ON)

# Linking: gold (binutils) links the test executables, which pull in
# OpenCV, libtorch and the families, in half bfd's time (2.7 s -> 1.3 s for
# the car detector's tests); about 80 links per cold build.
include(CheckLinkerFlag)
check_linker_flag(CXX -fuse-ld=gold IBRFLOW_HAVE_GOLD)
if(IBRFLOW_HAVE_GOLD)
  add_link_options(-fuse-ld=gold)
endif()
set(IBRFLOW_TEST_OPT "-O1" CACHE STRING "Optimisation of the test executables' own sources (empty: the build type's)")

set(IBRFLOW_PCH_HEADERS
  <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstring> <filesystem> <fstream>
  <functional> <map> <memory> <mutex> <optional> <set> <sstream> <string> <string_view>
  <thread> <unordered_map> <utility> <variant> <vector>
  <nlohmann/json.hpp> <spdlog/spdlog.h> <opencv2/core.hpp> <Eigen/Core>)

function(_ibrflow_pch_target flavour)
  set(name ibrflow_pch_${flavour})
  set(src ${CMAKE_BINARY_DIR}/ibrflow_pch/${flavour}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "// The precompiled header's own translation unit.\n")
  # An object library: its object is never linked, only its .gch used.
  add_library(${name} OBJECT ${src})
  if(flavour STREQUAL "exe" OR flavour STREQUAL "test")
    # Executables compile with -fPIE, libraries with -fPIC: match them.
    set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
    target_compile_options(${name} PRIVATE -fPIE)
  endif()
  target_link_libraries(${name} PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog opencv_core Eigen3::Eigen)
  set(headers ${IBRFLOW_PCH_HEADERS})
  if(flavour STREQUAL "test")
    target_link_libraries(${name} PRIVATE GTest::gtest GTest::gmock)
    list(APPEND headers <gtest/gtest.h> <gmock/gmock.h>)
  endif()
  if(flavour STREQUAL "lib_hidden")
    set_target_properties(${name} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  endif()
  # One header file naming them, so the generator expression (C++ only)
  # holds a path rather than a list of <...> names.
  list(TRANSFORM headers PREPEND "#include ")
  list(JOIN headers "\n" lines)
  set(header ${CMAKE_BINARY_DIR}/ibrflow_pch/${flavour}.h)
  file(CONFIGURE OUTPUT ${header} CONTENT "${lines}\n")
  target_precompile_headers(${name} PRIVATE "$<$<COMPILE_LANGUAGE:CXX>:${header}>")
endfunction()

# True when `target` or what it links (in this project, transitively) is
# one of the libraries whose flags or defines make GCC refuse the PCH.
function(_ibrflow_links_pch_breaker target out)
  set(${out} FALSE PARENT_SCOPE)
  get_target_property(type ${target} TYPE)
  set(libs "")
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(libs ${target} LINK_LIBRARIES)
  endif()
  _ibrflow_usage_breaks_pch("${libs}" found)
  set(${out} ${found} PARENT_SCOPE)
endfunction()

# What a target's usage requirements pass on (PUBLIC and INTERFACE links,
# not PRIVATE ones: a static family's PRIVATE CGAL is only linked).
function(_ibrflow_usage_breaks_pch libs out)
  set(${out} FALSE PARENT_SCOPE)
  foreach(l ${libs})
    if(l MATCHES "^(torch|torch_library|CGAL::CGAL|CGAL::Eigen3_support)$")
      set(${out} TRUE PARENT_SCOPE)
      return()
    endif()
    if(TARGET ${l})
      get_target_property(imported ${l} IMPORTED)
      if(NOT imported)
        get_target_property(ilibs ${l} INTERFACE_LINK_LIBRARIES)
        if(ilibs)
          _ibrflow_usage_breaks_pch("${ilibs}" sub)
          if(sub)
            set(${out} TRUE PARENT_SCOPE)
            return()
          endif()
        endif()
      endif()
    endif()
  endforeach()
endfunction()

function(_ibrflow_is_test_executable target out)
  set(${out} FALSE PARENT_SCOPE)
  get_target_property(type ${target} TYPE)
  if(IBRFLOW_BUILD_TESTS AND type STREQUAL "EXECUTABLE")
    get_target_property(libs ${target} LINK_LIBRARIES)
    if(libs MATCHES "GTest::|ibrflow_testutil")
      set(${out} TRUE PARENT_SCOPE)
    endif()
  endif()
endfunction()

function(_ibrflow_collect_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    _ibrflow_collect_targets(${sub} more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

# Gives every C++ target of the build the PCH of its kind, and the test
# executables their optimisation level; called once, at the end of the
# top-level CMakeLists.txt, when every target exists.
function(ibrflow_tune_build)
  _ibrflow_collect_targets(${PROJECT_SOURCE_DIR} targets)
  if(IBRFLOW_TEST_OPT)
    foreach(t ${targets})
      _ibrflow_is_test_executable(${t} is_test)
      if(is_test)
        # After the build type's flags on the command line, so it wins.
        target_compile_options(${t} PRIVATE ${IBRFLOW_TEST_OPT})
      endif()
    endforeach()
  endif()
  if(NOT IBRFLOW_PCH OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    return()
  endif()
  set(flavours lib_hidden lib exe)
  if(IBRFLOW_BUILD_TESTS)
    list(APPEND flavours test)
  endif()
  foreach(f ${flavours})
    _ibrflow_pch_target(${f})
  endforeach()
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    get_target_property(opt_out ${t} IBRFLOW_NO_PCH)
    if(t MATCHES "^ibrflow_pch_" OR opt_out OR NOT type MATCHES "^(EXECUTABLE|STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY)$")
      continue()
    endif()
    get_target_property(sources ${t} SOURCES)
    list(FILTER sources INCLUDE REGEX "\\.(cpp|cc|cxx)$")
    _ibrflow_links_pch_breaker(${t} breaker)
    if(NOT sources OR breaker)
      continue()
    endif()
    if(type STREQUAL "EXECUTABLE")
      _ibrflow_is_test_executable(${t} is_test)
      set(flavour exe)
      if(is_test)
        set(flavour test)
      endif()
    else()
      get_target_property(vis ${t} CXX_VISIBILITY_PRESET)
      set(flavour lib)
      if(vis STREQUAL "hidden")
        set(flavour lib_hidden)
      endif()
    endif()
    target_precompile_headers(${t} REUSE_FROM ibrflow_pch_${flavour})
    # Everything the headers need to be found (and parsed the same way)
    # where the .gch is not usable, and the defines it was built with;
    # include paths and defines only: nothing extra is linked.
    foreach(dep nlohmann_json::nlohmann_json spdlog::spdlog opencv_core Eigen3::Eigen)
      target_include_directories(${t} SYSTEM PRIVATE $<TARGET_PROPERTY:${dep},INTERFACE_INCLUDE_DIRECTORIES>)
      target_compile_definitions(${t} PRIVATE $<TARGET_PROPERTY:${dep},INTERFACE_COMPILE_DEFINITIONS>)
    endforeach()
  endforeach()
endfunction()

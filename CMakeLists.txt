cmake_minimum_required(VERSION 3.25)
project(spinvar VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SPINVAR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPINVAR_TSAN "Build with ThreadSanitizer (for the parallel tests)" OFF)
option(SPINVAR_BUILD_TESTS "Build the tests" ON)
option(SPINVAR_BUILD_BENCHMARKS "Build the benchmark program" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-deprecated-declarations)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 warns inside libstdc++'s std::string at -O2 where nothing overflows (GCC PR 105329,
  # 105651): noise that would hide a real warning. The sanitizer build checks bounds at run time.
  add_compile_options(-Wno-stringop-overflow -Wno-array-bounds -Wno-stringop-overread -Wno-restrict)
endif()
if(SPINVAR_SANITIZE)
  # -O1 keeps the autodiff kernels fast enough; asserts (Eigen's size checks) stay on in Debug.
  # -g1 (line tables) is all a sanitizer report needs and compiles the kernels a third faster.
  add_compile_options(-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SPINVAR_TSAN)
  add_compile_options(-O1 -g1 -fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(TBB REQUIRED)
find_package(Boost 1.81 REQUIRED COMPONENTS json program_options filesystem)

# Everything lands beside the spinvar binary; plugins in its plugins/ folder.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set(SPINVAR_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/plugins)

# The library by stage of the flow (framework/src/<stage>/); the command is cli/.
file(GLOB_RECURSE SPINVAR_CORE_SOURCES CONFIGURE_DEPENDS framework/src/*.cpp)
list(FILTER SPINVAR_CORE_SOURCES EXCLUDE REGEX "/framework/src/cli/")
add_library(spinvar_core SHARED ${SPINVAR_CORE_SOURCES})
add_library(spinvar::framework ALIAS spinvar_core)
if(SPINVAR_SANITIZE)
  # The kernel's autodiff instantiations without UBSan's checks (ASan's stay): the same template
  # code is checked in its double instantiation (kernel/dynamics.cpp), and UBSan doubled these
  # sources' compile time, the longest of the sanitizer build (docs/performance.md).
  set_source_files_properties(
    framework/src/kernel/dynamics_forward.cpp framework/src/kernel/dynamics_hyper.cpp
    framework/src/kernel/dynamics_parameters.cpp framework/src/kernel/dynamics_second_order.cpp
    TARGET_DIRECTORY spinvar_core PROPERTIES COMPILE_OPTIONS -fno-sanitize=undefined)
endif()
set_target_properties(spinvar_core PROPERTIES EXPORT_NAME framework)
target_compile_features(spinvar_core PUBLIC cxx_std_20)
target_include_directories(spinvar_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/framework/include> $<INSTALL_INTERFACE:include>)
# The library's internal headers (framework/src/<stage>/*.hpp), never installed.
target_include_directories(spinvar_core PRIVATE ${CMAKE_SOURCE_DIR}/framework/src)
target_link_libraries(spinvar_core PUBLIC Eigen3::Eigen Boost::json Boost::filesystem
                      TBB::tbb NLopt::nlopt ${CMAKE_DL_LIBS})
# Single-threaded kernels: no threaded BLAS or OpenMP inside TBB tasks.
target_compile_definitions(spinvar_core PUBLIC EIGEN_DONT_PARALLELIZE BOOST_DLL_USE_STD_FS)
# The third-party headers most sources include, parsed once per build (docs/performance.md).
target_precompile_headers(spinvar_core PRIVATE <Eigen/Dense> <boost/json.hpp> <algorithm> <cmath>
                          <functional> <memory> <span> <string> <vector>)

file(GLOB SPINVAR_CLI_SOURCES CONFIGURE_DEPENDS framework/src/cli/*.cpp)
add_executable(spinvar ${SPINVAR_CLI_SOURCES})
target_link_libraries(spinvar PRIVATE spinvar_core Boost::program_options)
target_include_directories(spinvar PRIVATE ${CMAKE_SOURCE_DIR}/framework/src)
# What spinvar --version prints beside the plugin API version.
target_compile_definitions(spinvar PRIVATE SPINVAR_VERSION="${PROJECT_VERSION}"
                           SPINVAR_BUILD_TYPE="$<CONFIG>")
set_target_properties(spinvar PROPERTIES INSTALL_RPATH "$ORIGIN/../lib")
# The command with every shipped plugin; a run that needs one plugin builds spinvar and it alone
# (scripts/paper.sh).
add_custom_target(spinvar_plugins ALL DEPENDS spinvar)

# A model plugin: a MODULE library in the build's plugins/ folder, loaded at run time.
include(cmake/SpinvarPlugin.cmake)

file(GLOB SPINVAR_PLUGIN_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS plugins/*)
foreach(dir ${SPINVAR_PLUGIN_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Installation: the plugin development kit (headers, library, CMake package), the command, the
# shipped plugins (by spinvar_add_plugin), the model and study files.
include(CMakePackageConfigHelpers)
install(TARGETS spinvar_core EXPORT spinvarTargets LIBRARY DESTINATION lib)
install(TARGETS spinvar RUNTIME DESTINATION bin)
# The kit's headers: the stages marked "kit" in framework/layers.txt (the plugin API and what it
# includes); the other stages' headers are the library's own and are not installed.
file(STRINGS framework/layers.txt SPINVAR_KIT_LINES REGEX "^[a-z]+ +kit( |$)")
foreach(line ${SPINVAR_KIT_LINES})
  string(REGEX MATCH "^[a-z]+" stage "${line}")
  install(DIRECTORY framework/include/spinvar/${stage} DESTINATION include/spinvar)
endforeach()
install(EXPORT spinvarTargets NAMESPACE spinvar:: DESTINATION lib/cmake/spinvar)
configure_package_config_file(cmake/spinvarConfig.cmake.in
  ${CMAKE_BINARY_DIR}/spinvarConfig.cmake INSTALL_DESTINATION lib/cmake/spinvar)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/spinvarConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/spinvarConfig.cmake ${CMAKE_BINARY_DIR}/spinvarConfigVersion.cmake
  cmake/SpinvarPlugin.cmake DESTINATION lib/cmake/spinvar)
install(DIRECTORY models studies DESTINATION share/spinvar)

if(SPINVAR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

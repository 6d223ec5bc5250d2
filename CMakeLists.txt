cmake_minimum_required(VERSION 3.25)
project(orbitrace VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ORBITRACE_SANITIZERS "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ORBITRACE_TESTS "Build the GoogleTest suites" ON)
option(ORBITRACE_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ORBITRACE_FUZZ "Build the libFuzzer targets (clang; implies ASan + UBSan)" OFF)

include(GNUInstallDirs)

# Dependency versions are pinned here, in one place (Debian bookworm packages).
find_package(glm REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(TinyGLTF 2.7 REQUIRED)
find_package(draco 1.5 REQUIRED CONFIG)          # KHR_draco_mesh_compression
find_package(meshoptimizer 0.18 REQUIRED CONFIG)  # EXT_meshopt_compression
find_package(embree 3.13 REQUIRED CONFIG)
find_package(OpenImageIO 2.4 REQUIRED)
find_package(OpenEXR 3.1 REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

# Debian's OpenImageIO config lists /usr/include/opencv4, which need not exist: drop it
# instead of installing OpenCV.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
    get_target_property(dirs OpenImageIO::OpenImageIO ${prop})
    if(dirs)
        list(FILTER dirs EXCLUDE REGEX "opencv4")
        set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${dirs}")
    endif()
endforeach()

# Warnings, each flag for a reason.
add_library(orbitrace_warnings INTERFACE)
target_compile_options(orbitrace_warnings INTERFACE
    -Wall -Wextra            # the usual suspects
    -Wshadow                 # a shadowed loop variable in a sampler is a silent bug
    -Wnon-virtual-dtor       # Accelerator is a polymorphic seam
    -Wimplicit-fallthrough   # switch over material / light kinds
    -Wno-missing-field-initializers)  # designated initializers of config structs

add_library(orbitrace_options INTERFACE)
target_compile_features(orbitrace_options INTERFACE cxx_std_20)
target_compile_definitions(orbitrace_options INTERFACE
    GLM_ENABLE_EXPERIMENTAL
    ORBITRACE_VERSION="${PROJECT_VERSION}")
# Headers include each other by module ("camera/camera_path.h"); installed, they live under
# include/orbitrace/ and a user includes <orbitrace/sequence/sequence.h>.
target_include_directories(orbitrace_options INTERFACE
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/renderer>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/orbitrace> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Floating point exactly as written: no contraction into FMA (an image is the same on every
# x86-64 CPU, whichever SIMD clone runs), and neither errno from math functions nor FP traps,
# which nothing here reads or enables. Without those two, square roots and selects are
# branches and the integrator's lane loops over a group of paths do not vectorise.
target_compile_options(orbitrace_options INTERFACE -ffp-contract=off -fno-math-errno -fno-trapping-math)
if(ORBITRACE_FUZZ)
    target_compile_options(orbitrace_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(orbitrace_options INTERFACE -fsanitize=address,undefined)
elseif(ORBITRACE_SANITIZERS)
    target_compile_options(orbitrace_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(orbitrace_options INTERFACE -fsanitize=address,undefined)
endif()

# One library per module under renderer/; sources are globbed so a module grows without
# CMake edits. Each third-party library is linked by the one module that uses it.
function(orbitrace_module name)
    cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
    file(GLOB srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/renderer/${name}/*.cpp)
    if(srcs)
        add_library(orbitrace_${name} STATIC ${srcs})
        target_link_libraries(orbitrace_${name} PUBLIC orbitrace_options ${M_DEPS} PRIVATE orbitrace_warnings)
    else()
        add_library(orbitrace_${name} INTERFACE)
        target_link_libraries(orbitrace_${name} INTERFACE orbitrace_options ${M_DEPS})
    endif()
endfunction()

orbitrace_module(core       DEPS glm::glm nlohmann_json::nlohmann_json)
orbitrace_module(camera     DEPS orbitrace_core)
orbitrace_module(imageio    DEPS orbitrace_core OpenEXR::OpenEXR ${CMAKE_DL_LIBS})
orbitrace_module(scene      DEPS orbitrace_core orbitrace_camera orbitrace_imageio TinyGLTF::TinyGLTF TBB::tbb draco::draco meshoptimizer::meshoptimizer)
orbitrace_module(accel      DEPS orbitrace_scene embree)
orbitrace_module(film       DEPS orbitrace_core)
orbitrace_module(integrator DEPS orbitrace_film orbitrace_accel orbitrace_camera TBB::tbb Threads::Threads)
orbitrace_module(denoise    DEPS orbitrace_integrator TBB::tbb)
orbitrace_module(output     DEPS orbitrace_integrator orbitrace_denoise orbitrace_imageio)
orbitrace_module(sequence   DEPS orbitrace_output orbitrace_denoise orbitrace_scene orbitrace_camera)
orbitrace_module(golden     DEPS orbitrace_sequence orbitrace_imageio)

# OpenImageIO lives in a plugin, liborbitrace_oiio.so, that the imageio module dlopens on first
# use (renderer/imageio/oiio_plugin.h): Debian's OpenImageIO pulls in ~260 shared libraries, whose
# loading cost every command half a second (issue 23). Built beside build/orbitrace, installed in
# lib/orbitrace/; the executable finds it relative to itself, test programs at its build-tree path,
# programs of one's own through the run path orbitraceConfig.cmake gives them.
add_library(orbitrace_oiio MODULE ${PROJECT_SOURCE_DIR}/renderer/imageio/oiio/oiio_plugin.cpp)
target_link_libraries(orbitrace_oiio PRIVATE orbitrace_options OpenImageIO::OpenImageIO orbitrace_warnings)
set_target_properties(orbitrace_oiio PROPERTIES PREFIX lib OUTPUT_NAME orbitrace_oiio
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
file(RELATIVE_PATH ORBITRACE_PLUGIN_FROM_BIN ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/orbitrace)
set_source_files_properties(${PROJECT_SOURCE_DIR}/renderer/imageio/oiio_plugin.cpp PROPERTIES COMPILE_DEFINITIONS
    "ORBITRACE_OIIO_PLUGIN_NAME=\"$<TARGET_FILE_NAME:orbitrace_oiio>\";ORBITRACE_OIIO_PLUGIN_INSTALL_DIR=\"${ORBITRACE_PLUGIN_FROM_BIN}\";ORBITRACE_OIIO_PLUGIN_BUILD_PATH=\"$<TARGET_FILE:orbitrace_oiio>\"")
add_dependencies(orbitrace_imageio orbitrace_oiio)  # whatever links imageio gets the plugin built

set(ORBITRACE_MODULES core camera imageio scene accel film integrator denoise output sequence golden)

# The whole library as one target, orbitrace::orbitrace (examples/library uses it installed).
add_library(orbitrace_library INTERFACE)
foreach(m ${ORBITRACE_MODULES})
    target_link_libraries(orbitrace_library INTERFACE orbitrace_${m})
endforeach()
set_target_properties(orbitrace_library PROPERTIES EXPORT_NAME orbitrace)
add_library(orbitrace::orbitrace ALIAS orbitrace_library)

file(GLOB cli_srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/renderer/cli/*.cpp)
add_executable(orbitrace ${cli_srcs})
# The commands share CLI11 and nlohmann::json, most of each command file's compile time: they are
# compiled in two batches (a clean build's CLI 130 -> 45 s CPU).
set_target_properties(orbitrace PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
# --version names the commit it was built from: cmake/git_commit.cmake runs at every build and
# rewrites build/generated/git_commit.cpp only when `git describe` changed (a configure-time value
# would go stale at the next commit, a definition on the target would recompile every CLI file).
set(git_commit_cpp ${PROJECT_BINARY_DIR}/generated/git_commit.cpp)
add_custom_target(orbitrace_git_commit
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${git_commit_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
    BYPRODUCTS ${git_commit_cpp} VERBATIM)
target_sources(orbitrace PRIVATE ${git_commit_cpp})
set_source_files_properties(${git_commit_cpp} PROPERTIES GENERATED ON SKIP_UNITY_BUILD_INCLUSION ON)
add_dependencies(orbitrace orbitrace_git_commit)
target_link_libraries(orbitrace PRIVATE orbitrace_golden orbitrace_sequence orbitrace_output orbitrace_denoise orbitrace_scene orbitrace_camera CLI11::CLI11 nlohmann_json::nlohmann_json orbitrace_warnings)
set_target_properties(orbitrace PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# cmake --install: bin/orbitrace, the libraries, the headers under include/orbitrace/, the CMake
# package (find_package(orbitrace CONFIG) -> orbitrace::orbitrace) and the shipped scenes and paths.
include(CMakePackageConfigHelpers)
set(ORBITRACE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/orbitrace)
install(TARGETS orbitrace RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS orbitrace_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/orbitrace)
set(installed_libs orbitrace_library orbitrace_options orbitrace_warnings)
foreach(m ${ORBITRACE_MODULES})
    list(APPEND installed_libs orbitrace_${m})
endforeach()
install(TARGETS ${installed_libs} EXPORT orbitraceTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT orbitraceTargets NAMESPACE orbitrace:: DESTINATION ${ORBITRACE_CMAKE_DIR})
install(DIRECTORY renderer/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/orbitrace FILES_MATCHING PATTERN "*.h" PATTERN "cli" EXCLUDE PATTERN "oiio" EXCLUDE
        PATTERN "path_tracer.h" EXCLUDE)  # the integrator's internals (orbitrace::detail)
configure_package_config_file(cmake/orbitraceConfig.cmake.in ${PROJECT_BINARY_DIR}/orbitraceConfig.cmake
                              INSTALL_DESTINATION ${ORBITRACE_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/orbitraceConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/orbitraceConfig.cmake ${PROJECT_BINARY_DIR}/orbitraceConfigVersion.cmake
        DESTINATION ${ORBITRACE_CMAKE_DIR})
install(DIRECTORY scenes camera_paths DESTINATION ${CMAKE_INSTALL_DATADIR}/orbitrace)

if(ORBITRACE_FUZZ)
    # The loader computes sizes from numbers in the file: there, any unsigned wrap-around is a
    # finding, not arithmetic modulo 2^64 (issue 21).
    file(GLOB gltf_srcs ${PROJECT_SOURCE_DIR}/renderer/scene/gltf_*.cpp)
    set_source_files_properties(${gltf_srcs} PROPERTIES COMPILE_OPTIONS
        "-fsanitize=unsigned-integer-overflow;-fno-sanitize-recover=unsigned-integer-overflow;-fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/fuzz/unsigned_overflow.ignore")
    add_subdirectory(fuzz)
endif()
if(ORBITRACE_TESTS)
    # In the fuzz tree too: tools/run_tests.sh runs the library unit tests there under ASan +
    # UBSan, so CI compiles the libraries with sanitizers once, not twice.
    enable_testing()
    add_subdirectory(tests)
endif()
if(ORBITRACE_BENCHMARKS AND NOT ORBITRACE_FUZZ AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
endif()

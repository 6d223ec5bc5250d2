find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per module directory: tests/<module>/*_test.cpp -> test_<module>.
# Tests find shipped files through ORBITRACE_SOURCE_DIR and the third-party models of tests/data/models
# through ORBITRACE_TEST_MODELS_DIR. They read nothing outside the repository (tests/repo_test.sh checks).
set(ORBITRACE_TEST_TIMEOUT 600)

function(orbitrace_test_module module)
    cmake_parse_arguments(T "" "LABEL" "DEPS" ${ARGN})
    file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
    if(NOT srcs)
        return()
    endif()
    file(GLOB helpers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
    add_executable(test_${module} ${srcs} ${helpers})
    # Compiled in batches of 8 files: GoogleTest, nlohmann::json and the renderer's headers are most
    # of a test file's compile time (a clean build's tests ~470 -> 230 s CPU). So a test file's
    # helpers must not clash with another file's in its module: where they would, they live in a
    # namespace named after the file (e.g. bsdf_tests) instead of an anonymous one.
    set_target_properties(test_${module} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
    target_link_libraries(test_${module} PRIVATE ${T_DEPS} GTest::gtest GTest::gmock GTest::gtest_main orbitrace_warnings)
    target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(test_${module} PRIVATE
        ORBITRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        ORBITRACE_TEST_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/models"
        ORBITRACE_BINARY="$<TARGET_FILE:orbitrace>")
    if(module STREQUAL "cli" OR module STREQUAL "golden" OR module STREQUAL "denoise")
        add_dependencies(test_${module} orbitrace)  # CLI and golden tests run the executable
    endif()
    if(NOT T_LABEL)
        set(T_LABEL unit)
    endif()
    gtest_discover_tests(test_${module} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${ORBITRACE_TEST_TIMEOUT}
        DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()

orbitrace_test_module(core       DEPS orbitrace_core)
orbitrace_test_module(camera     DEPS orbitrace_camera)
orbitrace_test_module(imageio    DEPS orbitrace_imageio OpenImageIO::OpenImageIO)  # test images written by OIIO directly
orbitrace_test_module(scene      DEPS orbitrace_scene)
orbitrace_test_module(accel      DEPS orbitrace_accel)
orbitrace_test_module(film       DEPS orbitrace_film)
orbitrace_test_module(integrator DEPS orbitrace_output)
orbitrace_test_module(output     DEPS orbitrace_output)
orbitrace_test_module(sequence   DEPS orbitrace_sequence)
orbitrace_test_module(denoise    DEPS orbitrace_denoise orbitrace_output)
orbitrace_test_module(cli        DEPS orbitrace_golden OpenImageIO::OpenImageIO)
orbitrace_test_module(golden     DEPS orbitrace_golden LABEL golden)
# A clean clone has no ctest timing history, so `ctest -j` would start the few long scripts below
# in declaration order, late, and wait for them at the end: their COST (seconds, measured) starts
# them first.
add_test(NAME farm.slurm_array COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/slurm_test.sh $<TARGET_FILE:orbitrace> ${PROJECT_SOURCE_DIR})
set_tests_properties(farm.slurm_array PROPERTIES LABELS farm TIMEOUT 600 SKIP_RETURN_CODE 77 COST 50)
add_test(NAME repo.self_contained COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/repo_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(repo.self_contained PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME install.library_example COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(install.library_example PROPERTIES LABELS unit TIMEOUT 300 COST 12)
add_test(NAME docs.commands_run COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_commands_test.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:orbitrace>)
set_tests_properties(docs.commands_run PROPERTIES LABELS unit TIMEOUT 300)
add_test(NAME farm.summary_frames COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/farm/summary_test.sh $<TARGET_FILE:orbitrace> ${PROJECT_SOURCE_DIR})
set_tests_properties(farm.summary_frames PROPERTIES LABELS unit TIMEOUT 120 COST 25)

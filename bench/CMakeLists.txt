find_package(benchmark REQUIRED)
add_executable(orbitrace_bench render_bench.cpp)
target_link_libraries(orbitrace_bench PRIVATE orbitrace_sequence benchmark::benchmark orbitrace_warnings)
target_compile_definitions(orbitrace_bench PRIVATE ORBITRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(orbitrace_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# Compact in-memory textures against OpenImageIO's TextureSystem over maketx .tx files (issue 23).
add_executable(texture_lookup_bench texture_lookup_bench.cpp)
target_link_libraries(texture_lookup_bench PRIVATE orbitrace_scene OpenImageIO::OpenImageIO orbitrace_warnings)
target_compile_definitions(texture_lookup_bench PRIVATE ORBITRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(texture_lookup_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The denoiser's relMSE table and cost (issue 17); a plain program: its references are renders.
add_executable(orbitrace_denoise_bench denoise_bench.cpp)
target_link_libraries(orbitrace_denoise_bench PRIVATE orbitrace_denoise orbitrace_output orbitrace_warnings)
target_compile_definitions(orbitrace_denoise_bench PRIVATE ORBITRACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(orbitrace_denoise_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

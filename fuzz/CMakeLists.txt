# libFuzzer targets (clang only): cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
#   -DORBITRACE_FUZZ=ON, then tools/run_fuzzers.sh. Every library is built with ASan + UBSan and
# fuzzer coverage instrumentation; the targets link libFuzzer's main.
foreach(target camera_path gltf exr golden_manifest)
    add_executable(fuzz_${target} ${target}_fuzz.cpp)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_camera_path PRIVATE orbitrace_camera)
target_link_libraries(fuzz_gltf PRIVATE orbitrace_scene)
target_link_libraries(fuzz_exr PRIVATE orbitrace_imageio)
target_link_libraries(fuzz_golden_manifest PRIVATE orbitrace_golden)

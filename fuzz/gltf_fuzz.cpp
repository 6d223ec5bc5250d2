// libFuzzer target: the glTF / GLB loader. Any input must either load into a Scene whose
// indices are all in range, or be rejected with an InputError; nothing else may escape.
#include "core/error.h"
#include "scene/gltf_loader.h"

#include <cstdint>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    orbitrace::LoadOptions opt;
    opt.warn = [](const std::string&) {};
    try {
        // No base folder: external .bin files and images are simply missing.
        const orbitrace::Scene s = orbitrace::load_gltf_memory({data, size}, "/nonexistent", "fuzz.gltf", opt);
        for (const orbitrace::Instance& inst : s.instances) {
            if (inst.mesh >= s.meshes.size()) std::abort();
            const orbitrace::Mesh& m = s.meshes[inst.mesh];
            for (uint32_t i : m.indices)
                if (i >= m.positions.size()) std::abort();
            for (size_t t = 0; t < m.triangle_count(); ++t)
                if (s.material_of(uint32_t(&inst - s.instances.data()), uint32_t(t)) >= s.materials.size()) std::abort();
        }
    } catch (const orbitrace::InputError&) {
    }
    return 0;
}

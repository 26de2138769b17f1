// libFuzzer harness of the model-folder loader: the input is model.json, points.ply and graph.bin joined by
// fuzzsupport::FILE_SEPARATOR; they are written into a model folder whose grid.vdb is that of
// fuzzsupport::tinyModel() (OpenVDB's own reader is not ours to fuzz) and read back with loadModel and loadNavGraph.
#include "model/model_io.h"
#include "navgraph/graph_io.h"

#include "fuzz_models.h"
#include "fuzz_support.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string_view>

namespace {

/// A model folder whose grid.vdb the fuzz inputs share (OpenVDB's file reader is not ours to fuzz).
const std::filesystem::path& folder() {
    static const std::filesystem::path dir = [] {
        const auto d = fuzzsupport::scratchDir() / "model";
        if (auto s = host::saveModel(fuzzsupport::tinyModel(), d); !s) {
            std::fprintf(stderr, "fuzz_model_folder: cannot write the fixed model: %s\n", s.error().message.c_str());
            std::abort();
        }
        return d;
    }();
    return dir;
}

void write(const char* name, std::string_view bytes) {
    std::ofstream(folder() / name, std::ios::binary | std::ios::trunc)
        .write(bytes.data(), std::streamsize(bytes.size()));
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const auto parts = fuzzsupport::splitInput(data, size, 3);
    write("model.json", parts[0]);
    write("points.ply", parts[1]);
    write(host::GRAPH_BIN_FILE, parts[2]);
    (void)host::loadModel(folder());
    (void)host::loadNavGraph(folder());
    return 0;
}

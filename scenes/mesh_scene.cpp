namespace scenes {}
#include "scenes.h"
namespace scenes {
host::Result<BuiltScene> loadMeshScene(host::Context&, const MeshSceneConfig&, const std::filesystem::path&) { return host::Error::runtime("todo"); }
}

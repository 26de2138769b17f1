#include "ui/app/pipeline.h"

#include <system_error>

namespace ui {

bool hasStage(const std::string& /*name*/) { return false; }

host::Result<OpenedScene> openScene(host::Context& /*ctx*/, const std::vector<std::filesystem::path>& paths) {
    if (paths.empty()) return host::Error::badInput("open: no path given");
    for (const auto& p : paths) {
        std::error_code ec;
        if (!std::filesystem::exists(p, ec)) return host::Error::badInput(p.string() + ": no such file or folder");
    }
    return host::Error::runtime("opening scans needs the scan readers (host/io), which this build does not have yet");
}

host::Result<std::shared_ptr<const host::EnvironmentModel>> buildModel(host::Context& /*ctx*/,
                                                                        const PreprocessParams& /*params*/,
                                                                        const host::PointCloud& /*cloud*/) {
    return host::Error::runtime("building a model needs the model stage (host/model), which this build does not "
                                "have yet");
}

} // namespace ui

#include "core/json_file.h"

#include <fstream>

namespace host {

Result<nlohmann::json> readJsonFile(const std::filesystem::path& path) {
    std::error_code ec;
    std::ifstream f(path);
    if (!f || std::filesystem::is_directory(path, ec)) return Error::badInput(path.string() + ": cannot open it");
    try {
        return nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
        // Not only parse_error: a number too large for a double is out_of_range (406).
        return Error::badInput(path.string() + ": not valid JSON: " + e.what());
    }
}

} // namespace host

#pragma once
// The one reader of the JSON files a user hands in (standards, ability profiles, scene truth): the file read whole
// and parsed, every failure an error naming the file.

#include "core/result.h"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace host {

/// The parsed contents of a JSON file. BadInput naming the file: "PATH: cannot open it" when it does not open (or is
/// a folder), "PATH: not valid JSON: WHY" (nlohmann's reason, with the byte where parsing stopped) when it does not
/// parse. What the contents must be is the caller's to check.
Result<nlohmann::json> readJsonFile(const std::filesystem::path& path);

} // namespace host

#pragma once
// Strict parsing of numbers and vectors given by users (command lines, text files, scene descriptions).
// Rejects trailing garbage, NaN and infinity so that bad input never becomes a silently wrong answer.

#include "core/result.h"

#include <glm/vec3.hpp>

#include <string>
#include <string_view>

namespace host {

/// A finite double; `what` names the value in the error ("--voxel", "scan.xyz line 3").
Result<double> parseDouble(std::string_view text, std::string_view what);
/// A whole number in [minValue, maxValue].
Result<long long> parseInteger(std::string_view text, std::string_view what, long long minValue, long long maxValue);
/// Three finite numbers separated by commas: "X,Y,Z".
Result<glm::dvec3> parseVec3(std::string_view text, std::string_view what);

std::string formatVec3(const glm::dvec3& v, int decimals = 3);
/// A length for messages: "0.70 m".
std::string formatMetres(double v);

} // namespace host

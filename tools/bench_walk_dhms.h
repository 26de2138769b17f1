#pragma once
// bench_walk --dhms N: many DHMs walking the office's routes at once (bench_walk_dhms.cpp says what it measures).
#include <filesystem>
#include <string>

struct DhmsOptions {
    int dhms = 1000;                ///< DHMs walked, >= 1
    std::filesystem::path modelDir; ///< a model folder with its graph; empty: scan and model `scene` here
    std::string scene = "office";   ///< the built-in scene whose start/goal pairs are the routes (and the model)
    int threads = 0;                ///< worker threads; 0: one per hardware thread
};

/// Runs the benchmark and prints its figures; the exit status (0, 1 runtime failure, 2 bad input).
int benchDhms(const DhmsOptions& options);

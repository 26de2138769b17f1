// The Slurm scripts of walkscan batch (host/pipeline/batch.h) without a cluster: the model job's script run by bash
// with a command that fails records the failure, and the summary then gives it as every unwalked row's reason (the
// Slurm test, label slurm, runs the same through a real one-node Slurm where it can start).
#include "pipeline/batch.h"

#include "test_data.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include <sys/wait.h>

namespace {

std::string readText(const std::filesystem::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

TEST(BatchSlurmScripts, AFailedModelJobIsRecordedAndEveryUnwalkedRowSaysSo) {
    const auto dir = testsupport::scratchDir("batch-slurm-scripts");
    const auto slurm = dir / "slurm";
    std::filesystem::create_directories(slurm);
    // `false` stands for a walkscan command that fails (exit status 1).
    const auto scripts = host::batchSlurmScripts("false", slurm, 3, "walkscan");
    ASSERT_EQ(scripts.size(), 3u);
    std::map<std::string, std::string> byName(scripts.begin(), scripts.end());
    EXPECT_NE(byName["walks.sbatch"].find("#SBATCH --array=0-2"), std::string::npos) << byName["walks.sbatch"];
    EXPECT_NE(byName["walks.sbatch"].find("--row \"$SLURM_ARRAY_TASK_ID\""), std::string::npos);
    EXPECT_NE(byName["summary.sbatch"].find("--summary-only"), std::string::npos);
    for (const auto& [name, text] : scripts) {
        EXPECT_NE(text.find("#SBATCH --partition=walkscan"), std::string::npos) << name;
        std::ofstream(slurm / name) << text;
    }

    // The model job fails: its exit status is kept and the failure is recorded for the summary.
    const std::string run = "cd '" + dir.string() + "' && SLURM_JOB_ID=42 bash slurm/model.sbatch";
    const int status = std::system(run.c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 1);
    const std::string failed = readText(slurm / "model.failed");
    EXPECT_NE(failed.find("the model job 42 failed with exit status 1"), std::string::npos) << failed;

    // The summary job walks nothing and reports the three rows as not run, with that reason.
    std::vector<host::BatchRow> rows(3);
    for (size_t i = 0; i < rows.size(); ++i) {
        rows[i].line = i + 2;
        rows[i].source = "scan.ply";
        rows[i].sourcePath = dir / "scan.ply";
        rows[i].name = "00" + std::to_string(i + 1) + "-builtin-adult";
    }
    host::BatchOptions options;
    options.out = dir;
    options.summaryOnly = true;
    host::Context ctx;
    auto summary = host::runBatch(ctx, host::PipelineConfig{}, rows, options);
    ASSERT_TRUE(summary.ok()) << summary.error().message;
    EXPECT_EQ(summary->failed, 3u);
    for (const auto& r : summary->rows) {
        EXPECT_FALSE(r.ok);
        EXPECT_EQ(r.reason, "not run: " + failed.substr(0, failed.find('\n'))) << r.reason;
    }
    const std::string csv = readText(dir / "batch.csv");
    EXPECT_NE(csv.find("not run: the model job 42 failed"), std::string::npos) << csv;
    EXPECT_FALSE(std::filesystem::exists(dir / "walks")) << "the summary creates no walk folder";

    // A model job that succeeds (`true`) clears an earlier failure.
    std::ofstream(slurm / "model.sbatch") << host::batchSlurmScripts("true", slurm, 3, "")[0].second;
    EXPECT_EQ(std::system(run.c_str()), 0);
    EXPECT_FALSE(std::filesystem::exists(slurm / "model.failed"));
}

} // namespace

#pragma once
// The stages `semfield run` chains, as the commands of each stage run them.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "semfield/coarse/coarse_geometry.h"
#include "semfield/pipeline/reconstruct.h"

namespace semfield::cli {

// `semfield coarse`: the dataset at `input` with coarse geometry from its images, into
// `output` (the output folder contract of docs/reliability.md).
void CoarseDatasetInto(const std::string& input, const std::string& output,
                       const CoarseOptions& options, bool overwrite);
void AddCoarseOptions(CLI::App* cmd, CoarseOptions& options);

// Reconstruct with progress lines, then the report (OUT/report); Ctrl-C or SIGTERM stops at a
// checkpoint. Returns the exit status (128 + signal when stopped).
int ReconstructWithProgress(const Dataset& dataset, ReconstructionOptions& options,
                            const std::string& output);

}  // namespace semfield::cli

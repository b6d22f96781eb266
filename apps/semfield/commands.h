#pragma once
// Each subcommand registers its options on the CLI11 app and returns the action that runs
// it once parsing has bound them.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "semfield/core/form_removal.h"
#include "semfield/core/scene_box.h"

namespace semfield::cli {

struct Command {
  CLI::App* subcommand;
  std::function<int()> run;  // returns the process exit status
};

Command AddPlanCommand(CLI::App& app);
Command AddInfoCommand(CLI::App& app);
Command AddReconstructCommand(CLI::App& app);
Command AddEvalCommand(CLI::App& app);
Command AddSimulateCommand(CLI::App& app);
Command AddBaselineCommand(CLI::App& app);
Command AddImportCommand(CLI::App& app);
Command AddCoarseCommand(CLI::App& app);
Command AddRunCommand(CLI::App& app);
Command AddProfileCommand(CLI::App& app);
Command AddExtractCommand(CLI::App& app);
Command AddHeightMapCommand(CLI::App& app);
Command AddReportCommand(CLI::App& app);
Command AddMeasureCommand(CLI::App& app);
Command AddEstimateCommand(CLI::App& app);
Command AddBatchCommand(CLI::App& app);

// A nesting index as typed after `option`: a length ≥ 0 (0: no filter), or "auto" (absent:
// the standard's default). InputError naming the option otherwise.
std::optional<double> ParseNestingIndex(const std::string& text, const std::string& option);
// none, plane or quadratic, and "line" for plane (a profile's least-squares line).
FormRemoval ParseForm(const std::string& text);

// --roi XMIN YMIN ZMIN XMAX YMAX ZMAX in µm as a box in scene units (`um` µm per unit);
// InputError naming --roi unless each min < max.
SceneBox RegionFromMicrometres(const std::vector<double>& roi_um, double um);

}  // namespace semfield::cli

// semfield command line: parse, bind to the library's Options, run, report.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <new>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "commands.h"
#include "semfield/core/error.h"

namespace {

// libgomp reads its wait policy once, as it loads, before main. By default a thread that
// reaches a barrier first spins for a while; passive lets it sleep at once, which leaves the
// CPU to the thread still in serial code and to the view maps' writer: the full-size
// reconstruction on 2 cores is faster so, with the same mesh (bench/README.md
// "Reconstruction"). So the program starts itself once more with OMP_WAIT_POLICY=passive
// (the README says so), unless the user set a policy or a spin count.
void PreferPassiveOpenMpWaits(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  std::error_code error;  // the binary's own path, so that the process keeps its name
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return;
  setenv("OMP_WAIT_POLICY", "passive", 1);
  execv(self.c_str(), argv);  // returns only if it failed: go on with libgomp's default
}

}  // namespace

int main(int argc, char** argv) {
  PreferPassiveOpenMpWaits(argv);
  CLI::App app{"semfield: 3D surface reconstruction of SEM specimens from multi-detector images"};
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Debug logging");
  std::vector<semfield::cli::Command> commands = {
      semfield::cli::AddPlanCommand(app),        semfield::cli::AddInfoCommand(app),
      semfield::cli::AddReconstructCommand(app), semfield::cli::AddEvalCommand(app),
      semfield::cli::AddSimulateCommand(app),    semfield::cli::AddBaselineCommand(app),
      semfield::cli::AddImportCommand(app),      semfield::cli::AddCoarseCommand(app),
      semfield::cli::AddRunCommand(app),         semfield::cli::AddProfileCommand(app),
      semfield::cli::AddExtractCommand(app),     semfield::cli::AddHeightMapCommand(app),
      semfield::cli::AddReportCommand(app),      semfield::cli::AddMeasureCommand(app),
      semfield::cli::AddEstimateCommand(app),    semfield::cli::AddBatchCommand(app),
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0; every mistake on the command line is a usage error, 2.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const semfield::InputError& e) {
    // An option's own parser (a form, a nesting index) refused its value.
    std::fprintf(stderr, "semfield: error: %s\n", e.what());
    return 2;
  }
  spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  spdlog::set_pattern("[%H:%M:%S] %^%l%$ %v");
  try {
    for (const auto& command : commands) {
      if (command.subcommand->parsed()) return command.run();
    }
  } catch (const semfield::InputError& e) {
    std::fprintf(stderr, "semfield: error: %s\n", e.what());
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that the OS refuses (a symlink loop, a folder where a file should
    // be, no permission, a full disk): input, not a bug. what() names the path(s) and reason.
    std::fprintf(stderr, "semfield: error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    // The memory estimates refuse what cannot fit before a run starts; this is what is left:
    // other programs took the memory meanwhile, or an estimate fell short.
    std::fprintf(stderr,
                 "semfield: error: out of memory (other programs may have taken it since the "
                 "run's estimate, or the estimate fell short); free memory or lower the sizes "
                 "(render.target_samples, field.log2_table_size, extract.resolution, eval "
                 "--samples), then run again (--resume continues training)\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfield: internal error: %s\n", e.what());
    return 3;
  }
  return 1;
}

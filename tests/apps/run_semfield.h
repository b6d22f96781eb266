#pragma once
// Runs the semfield program (SEMFIELD_CLI, set by CMake) as a user would, from a shell.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/temp_dir.h"

namespace semfield::testing {

struct CliResult {
  int status;
  std::string output;  // stdout and stderr
};

// `environment`: assignments for the shell to put before the program ("A=1 B=2").
inline CliResult RunSemfield(const std::string& arguments, const std::string& environment = "") {
  const std::string command = environment + " " + SEMFIELD_CLI + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, ""};
  std::string output;
  std::array<char, 4096> buffer;
  while (size_t n = fread(buffer.data(), 1, buffer.size(), pipe)) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

// The tiny simulated terrace the CLI tests share (48×36 px, 4 shadow rays, no SE images),
// written by `semfield simulate` into `folder`; `views`: the simulate options choosing the
// views (--views … or --tilt-…).
inline CliResult SimulateTinyTerrace(const std::string& folder, const std::string& views) {
  return RunSemfield("simulate --specimen terrace --size 48 36 " + views +
                     " --shadow-rays 4 --no-se -o " + folder);
}

// semfield with `arguments` (split at spaces) in the background, output into `log`.
inline pid_t Spawn(const std::string& arguments, const std::filesystem::path& log) {
  std::vector<std::string> words = {SEMFIELD_CLI};
  std::istringstream in(arguments);
  for (std::string w; in >> w;) words.push_back(w);
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t io;
  posix_spawn_file_actions_init(&io);
  posix_spawn_file_actions_addopen(&io, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&io, 1, 2);
  pid_t pid = 0;
  const int status = posix_spawn(&pid, SEMFIELD_CLI, &io, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&io);
  return status == 0 ? pid : -1;
}

// Waits until the log shows `text` (or 120 s pass).
inline bool WaitForLog(const std::filesystem::path& log, const std::string& text) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (Slurp(log).find(text) == std::string::npos) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

}  // namespace semfield::testing

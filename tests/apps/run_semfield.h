#pragma once
// Runs the semfield program (SEMFIELD_CLI, set by CMake) as a user would, from a shell.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace semfield::testing {

struct CliResult {
  int status;
  std::string output;  // stdout and stderr
};

inline CliResult RunSemfield(const std::string& arguments) {
  const std::string command = std::string(SEMFIELD_CLI) + " " + arguments + " 2>&1";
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

}  // namespace semfield::testing

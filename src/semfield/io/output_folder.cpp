#include "semfield/io/output_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <regex>

#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

constexpr char kLockFile[] = ".semfield.lock";
constexpr char kManifestFile[] = "outputs.json";
constexpr char kManifestFormat[] = "semfield-outputs/1";
constexpr char kStagingFolder[] = ".semfield.staging";
// Written into the staging folder when its result is complete: the outputs it replaces.
constexpr char kCompleteFile[] = ".complete.json";

// A recorded path must stay inside the folder: the manifest is a file anyone could edit.
bool Inside(const std::string& relative) {
  const fs::path p(relative);
  if (p.empty() || p.is_absolute()) return false;
  for (const fs::path& part : p)
    if (part == "..") return false;
  return true;
}

// The first part of `inner` relative to `outer`, or "" if it does not lie inside it.
fs::path FirstPartInside(const fs::path& inner, const fs::path& outer) {
  const fs::path relative = inner.lexically_relative(outer);
  if (relative.empty() || *relative.begin() == ".." || *relative.begin() == ".") return {};
  return *relative.begin();
}

// The path as the OS resolves it; nullopt where it cannot (the OS's reason then comes with
// the first use of the path).
std::optional<fs::path> Resolved(const fs::path& path) {
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) return std::nullopt;
  return resolved;
}

bool IsOneOf(const fs::path& part, const std::vector<std::string>& outputs) {
  for (const std::string& o : outputs)
    if (part == *fs::path(o).begin()) return true;
  return false;
}

}  // namespace

OutputFolder::OutputFolder(const fs::path& path, std::string command)
    : path_(path), command_(std::move(command)) {
  std::error_code ec;
  fs::create_directories(path_, ec);
  if (ec) ThrowFileError(path_, "cannot create the output folder: " + ec.message());
  if (!fs::is_directory(path_)) ThrowFileError(path_, "is not a folder");
  const fs::path lock = path_ / kLockFile;
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) ThrowFileError(lock, std::string("cannot open: ") + std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (error == EWOULDBLOCK)
      ThrowFileError(path_, "another semfield run is writing into this folder");
    ThrowFileError(lock, std::string("cannot lock: ") + std::strerror(error));
  }
  const fs::path manifest = path_ / kManifestFile;
  try {
    if (fs::exists(manifest)) {
      try {
        std::ifstream in(manifest);
        const nlohmann::json j = nlohmann::json::parse(in);
        if (j.at("format") != kManifestFormat)
          ThrowFileError(manifest, "is not a semfield manifest");
        previous_command_ = j.at("command").get<std::string>();
        for (const std::string& p : j.at("outputs").get<std::vector<std::string>>())
          if (Inside(p)) recorded_.insert(p);
      } catch (const nlohmann::json::exception& e) {
        ThrowFileError(manifest, std::string("corrupt: ") + e.what());
      }
    }
    if (fs::exists(staging() / kCompleteFile)) {
      FinishReplacement();
    } else if (fs::exists(fs::symlink_status(staging()))) {
      std::error_code ec;
      fs::remove_all(staging(), ec);
      if (ec)
        ThrowFileError(staging(), "cannot remove an unfinished run's outputs: " + ec.message());
    }
  } catch (...) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw;
  }
  RemoveStaleTemporaries();
}

fs::path OutputFolder::staging() const { return path_ / kStagingFolder; }

void OutputFolder::RemoveStaleTemporaries() const {
  // The names io/atomic_file.cpp and field/parameter_file.cpp write to before renaming.
  static const std::regex temporary(R"(^\..+\.tmp[0-9]+$|^.+\.bin\.tmp$)");
  std::error_code ec;
  std::vector<fs::path> stale;
  for (auto it = fs::recursive_directory_iterator(path_, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it.depth() >= 2) it.disable_recursion_pending();
    if (it->is_regular_file(ec) && std::regex_match(it->path().filename().string(), temporary))
      stale.push_back(it->path());
  }
  for (const fs::path& p : stale) fs::remove(p, ec);
}

OutputFolder::~OutputFolder() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // closing releases the flock
}

void OutputFolder::StartFresh(const std::vector<std::string>& outputs, bool overwrite) {
  for (const std::string& o : UnrecordedOutputs(outputs, overwrite)) {
    std::error_code ec;
    fs::remove_all(path_ / o, ec);
    if (ec) ThrowFileError(path_ / o, "cannot remove: " + ec.message());
  }
  RemoveRecordedOutputs();
  Record(outputs);
}

std::vector<std::string> OutputFolder::UnrecordedOutputs(const std::vector<std::string>& outputs,
                                                         bool overwrite) const {
  if (!overwrite && !previous_command_.empty() && previous_command_ != command_)
    ThrowFileError(path_,
                   "holds the outputs of `semfield " + previous_command_ +
                       "`: write into another folder, or overwrite them (which removes them)");
  std::vector<std::string> replaced;
  for (const std::string& o : outputs) {
    if (!Inside(o)) throw std::logic_error("OutputFolder: '" + o + "' is not inside");
    if (!fs::exists(fs::symlink_status(path_ / o)) || recorded_.count(o)) continue;
    if (!overwrite)
      ThrowFileError(path_ / o,
                     "exists and no semfield run recorded it: write into another "
                     "folder, or overwrite it (which removes it)");
    replaced.push_back(o);
  }
  return replaced;
}

fs::path OutputFolder::StartStaged(const std::vector<std::string>& outputs, bool overwrite) {
  replaced_ = UnrecordedOutputs(outputs, overwrite);
  std::error_code ec;
  fs::remove_all(staging(), ec);
  fs::create_directories(staging(), ec);
  if (ec) ThrowFileError(staging(), "cannot create: " + ec.message());
  staged_ = outputs;
  return staging();
}

void OutputFolder::Commit() {
  if (staged_.empty()) throw std::logic_error("OutputFolder::Commit without StartStaged");
  // What the run wrote, of what it may write (a dataset without SE images has no SE/), and
  // what goes: everything the manifest lists and the user's files `overwrite` let it replace.
  std::vector<std::string> written, removed(replaced_);
  for (const std::string& o : staged_)
    if (fs::exists(fs::symlink_status(staging() / o))) written.push_back(o);
  removed.insert(removed.end(), recorded_.begin(), recorded_.end());
  // All it may write is recorded, as StartFresh records it: a file another command adds
  // there later (eval's metrics.json in a baseline) is the next run's to replace.
  const nlohmann::json record = {
      {"command", command_}, {"outputs", written}, {"removed", removed}, {"recorded", staged_}};
  WriteTextAtomically(staging() / kCompleteFile, record.dump(2) + "\n");
  FinishReplacement();
  staged_.clear();
  replaced_.clear();
}

void OutputFolder::FinishReplacement() {
  const fs::path complete = staging() / kCompleteFile;
  std::vector<std::string> outputs, removed, recorded;
  std::string command;
  try {
    std::ifstream in(complete);
    const nlohmann::json j = nlohmann::json::parse(in);
    outputs = j.at("outputs").get<std::vector<std::string>>();
    removed = j.at("removed").get<std::vector<std::string>>();
    recorded = j.at("recorded").get<std::vector<std::string>>();
    command = j.at("command").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    ThrowFileError(complete, std::string("corrupt: ") + e.what() +
                                 " (remove the folder .semfield.staging, and check the results "
                                 "beside it: a replacement of them was interrupted)");
  }
  for (const std::vector<std::string>* list : {&outputs, &removed, &recorded})
    for (const std::string& p : *list)
      if (!Inside(p)) ThrowFileError(complete, "lists '" + p + "', which is not inside the folder");
  // The earlier outputs the new run does not replace go first; then each written output
  // replaces its namesake. Each step can be repeated after a kill: a moved output is no
  // longer in the staging folder, a removed one no longer there.
  for (const std::string& p : removed) {
    if (std::find(outputs.begin(), outputs.end(), p) != outputs.end()) continue;
    std::error_code ec;
    fs::remove_all(path_ / p, ec);
    if (ec) ThrowFileError(path_ / p, "cannot remove the earlier run's output: " + ec.message());
  }
  for (const std::string& o : outputs) {
    const fs::path from = staging() / o, to = path_ / o;
    if (!fs::exists(fs::symlink_status(from))) continue;
    std::error_code ec;
    fs::remove_all(to, ec);
    if (!ec) fs::create_directories(to.parent_path(), ec);
    if (!ec) fs::rename(from, to, ec);
    if (ec) ThrowFileError(to, "cannot replace the earlier output: " + ec.message());
  }
  std::error_code ec;
  recorded_ = std::set<std::string>(recorded.begin(), recorded.end());
  previous_command_ = command;
  WriteManifest(command);
  fs::remove_all(staging(), ec);
}

void OutputFolder::RemoveRecordedOutputs() {
  for (const std::string& p : recorded_) {
    std::error_code ec;
    fs::remove_all(path_ / p, ec);
    if (ec) ThrowFileError(path_ / p, "cannot remove the earlier run's output: " + ec.message());
  }
  recorded_.clear();
  WriteManifest();
}

void OutputFolder::Record(const std::vector<std::string>& paths) {
  bool added = false;
  for (const std::string& p : paths) {
    if (!Inside(p)) throw std::logic_error("OutputFolder::Record: '" + p + "' is not inside");
    added |= recorded_.insert(fs::path(p).lexically_normal().string()).second;
  }
  if (added) WriteManifest();
}

void OutputFolder::WriteManifest(const std::string& command) const {
  const nlohmann::json j = {
      {"format", kManifestFormat},
      {"command", command.empty() ? command_ : command},
      {"outputs", std::vector<std::string>(recorded_.begin(), recorded_.end())}};
  WriteTextAtomically(path_ / kManifestFile, j.dump(2) + "\n");
}

bool HasUnfinishedReplacement(const fs::path& folder) {
  std::error_code ec;
  return fs::exists(folder / kStagingFolder / kCompleteFile, ec);
}

void CheckOutputOutside(const fs::path& output, const fs::path& folder,
                        const std::vector<std::string>& outputs, const std::string& what) {
  if (folder.empty()) return;  // a dataset in memory
  const auto out = Resolved(output), in = Resolved(folder);
  if (!out || !in) return;
  const fs::path part = FirstPartInside(*out, *in);
  if (!part.empty() && IsOneOf(part, outputs))
    ThrowFileError(output, "lies inside " + part.string() + " of " + what + " (" + folder.string() +
                               "), which its next run replaces: write into another folder");
}

void CheckInputOutside(const fs::path& input, const fs::path& output,
                       const std::vector<std::string>& outputs, const std::string& what) {
  if (input.empty()) return;  // a dataset in memory
  const auto in = Resolved(input), out = Resolved(output);
  if (!in || !out) return;
  if (*in == *out) ThrowFileError(output, "is " + what + ": write into another folder");
  const fs::path part = FirstPartInside(*in, *out);
  if (!part.empty() && IsOneOf(part, outputs))
    ThrowFileError(output, "would replace its " + part.string() + ", which holds " + what + " (" +
                               input.string() + "): write into another folder");
}

}  // namespace semfield

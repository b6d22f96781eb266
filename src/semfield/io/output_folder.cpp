#include "semfield/io/output_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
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

// A recorded path must stay inside the folder: the manifest is a file anyone could edit.
bool Inside(const std::string& relative) {
  const fs::path p(relative);
  if (p.empty() || p.is_absolute()) return false;
  for (const fs::path& part : p)
    if (part == "..") return false;
  return true;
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
  RemoveStaleTemporaries();
  const fs::path manifest = path_ / kManifestFile;
  if (!fs::exists(manifest)) return;
  try {
    std::ifstream in(manifest);
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("format") != kManifestFormat) ThrowFileError(manifest, "is not a semfield manifest");
    previous_command_ = j.at("command").get<std::string>();
    for (const std::string& p : j.at("outputs").get<std::vector<std::string>>())
      if (Inside(p)) recorded_.insert(p);
  } catch (const nlohmann::json::exception& e) {
    ::close(lock_fd_);
    ThrowFileError(manifest, std::string("corrupt: ") + e.what());
  } catch (...) {
    ::close(lock_fd_);
    throw;
  }
}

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
  if (!overwrite && !previous_command_.empty() && previous_command_ != command_)
    ThrowFileError(path_,
                   "holds the outputs of `semfield " + previous_command_ +
                       "`: write into another folder, or overwrite them (which removes them)");
  for (const std::string& o : outputs) {
    if (!fs::exists(fs::symlink_status(path_ / o)) || recorded_.count(o)) continue;
    if (!overwrite)
      ThrowFileError(path_ / o,
                     "exists and no semfield run recorded it: write into another "
                     "folder, or overwrite it (which removes it)");
    std::error_code ec;
    fs::remove_all(path_ / o, ec);
    if (ec) ThrowFileError(path_ / o, "cannot remove: " + ec.message());
  }
  RemoveRecordedOutputs();
  Record(outputs);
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

void OutputFolder::WriteManifest() const {
  const nlohmann::json j = {
      {"format", kManifestFormat},
      {"command", command_},
      {"outputs", std::vector<std::string>(recorded_.begin(), recorded_.end())}};
  WriteTextAtomically(path_ / kManifestFile, j.dump(2) + "\n");
}

}  // namespace semfield

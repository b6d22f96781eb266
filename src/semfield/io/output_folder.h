#pragma once
// The folder a command writes its results into (docs/reliability.md). A run holds it under
// an exclusive lock (flock on OUT/.semfield.lock: released by the kernel however the process
// ends), so two runs never write into one folder at once; and the folder keeps a manifest,
// OUT/outputs.json, of the files and folders semfield runs wrote there, so that a fresh run
// removes exactly those, and nothing else of the user's, before it writes.
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace semfield {

class OutputFolder {
 public:
  // Creates the folder if needed and locks it; InputError naming the folder if another
  // process holds it, or if it cannot be created or locked (with the OS's reason). Then
  // removes the temporary files that writes of a killed run left (".NAME.tmpDIGITS",
  // "NAME.bin.tmp"), in the folder and its subfolders: with the lock held no one else
  // writes them.
  OutputFolder(const std::filesystem::path& path, std::string command);
  ~OutputFolder();  // releases the lock
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // The command that last wrote here ("" for a folder without a manifest).
  const std::string& previous_command() const { return previous_command_; }

  // Readies the folder for a fresh run that writes `outputs` (names relative to the folder)
  // and records them. The outputs an earlier run of the same command recorded are removed.
  // InputError, unless `overwrite`, for a folder whose manifest is another command's, or that
  // holds one of `outputs` no manifest lists (a user's file); with `overwrite` those go too.
  void StartFresh(const std::vector<std::string>& outputs, bool overwrite);
  // Removes every file and folder the manifest lists, then the manifest's entries.
  void RemoveRecordedOutputs();
  // Adds paths relative to the folder ("mesh.ply", "views") to the manifest, which is
  // rewritten atomically. Record a path before writing it, so that the next fresh run also
  // removes what a run killed halfway left.
  void Record(const std::vector<std::string>& paths);

 private:
  void WriteManifest() const;
  void RemoveStaleTemporaries() const;

  std::filesystem::path path_;
  std::string command_, previous_command_;
  std::set<std::string> recorded_;
  int lock_fd_ = -1;
};

}  // namespace semfield

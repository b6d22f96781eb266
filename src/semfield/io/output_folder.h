#pragma once
// The folder a command writes its results into (docs/reliability.md). A run holds it under
// an exclusive lock (flock on OUT/.semfield.lock: released by the kernel however the process
// ends), so two runs never write into one folder at once; and the folder keeps a manifest,
// OUT/outputs.json, of the files and folders semfield runs wrote there, so that a fresh run
// removes exactly those, and nothing else of the user's, before it writes. A command whose
// result is a whole (a dataset, a baseline's mesh) builds the new one beside the old one, in
// OUT/.semfield.staging, and replaces the old one only when the new one is complete.
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace semfield {

class OutputFolder {
 public:
  // Creates the folder if needed and locks it; InputError naming the folder if another
  // process holds it, or if it cannot be created or locked (with the OS's reason). Then
  // finishes a replacement a killed run had begun (Commit below), or removes the staging
  // folder of a run that ended before its result was complete, and removes the temporary
  // files that writes of a killed run left (".NAME.tmpDIGITS", "NAME.bin.tmp"), in the folder
  // and its subfolders: with the lock held no one else writes them.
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
  // The same checks as StartFresh, but nothing is removed yet: returns the empty staging
  // folder, into which the run writes `outputs` (by the same relative names). Commit() then
  // replaces the earlier outputs by them; a run that fails or is stopped before leaves the
  // folder as it was.
  std::filesystem::path StartStaged(const std::vector<std::string>& outputs, bool overwrite);
  // Replaces the earlier outputs by the staged ones: removes what the manifest lists, moves
  // each staged output into place and records it. A run killed inside has its replacement
  // finished by the next one that takes the folder.
  void Commit();
  // Removes every file and folder the manifest lists, then the manifest's entries.
  void RemoveRecordedOutputs();
  // Adds paths relative to the folder ("mesh.ply", "views") to the manifest, which is
  // rewritten atomically. Record a path before writing it, so that the next fresh run also
  // removes what a run killed halfway left.
  void Record(const std::vector<std::string>& paths);

 private:
  void WriteManifest(const std::string& command = "") const;  // "": this command
  void RemoveStaleTemporaries() const;
  // The outputs of a fresh run that are unrecorded files of the folder, which `overwrite`
  // allows it to replace; InputError for another command's folder or, unless `overwrite`,
  // for such a file.
  std::vector<std::string> UnrecordedOutputs(const std::vector<std::string>& outputs,
                                             bool overwrite) const;
  void FinishReplacement();  // the second half of Commit, from the staging folder's record
  std::filesystem::path staging() const;

  std::filesystem::path path_;
  std::string command_, previous_command_;
  std::set<std::string> recorded_;
  std::vector<std::string> staged_;    // what StartStaged's run may write
  std::vector<std::string> replaced_;  // the user's files among them, which `overwrite` allows
  int lock_fd_ = -1;
};

// Whether a run was stopped while it replaced the results in `folder` by new ones: they are
// then partly old and partly new until the next command that takes the folder finishes it.
// Readers (ReadDataset, ResultFolder::Open) refuse such a folder.
bool HasUnfinishedReplacement(const std::filesystem::path& folder);

// InputError naming `output` if a command would write over what it reads: `input` is the
// output folder itself, or lies inside one of `outputs` (names relative to the output folder,
// which a fresh run replaces). `what` says what the input is ("the dataset it reads").
void CheckInputOutside(const std::filesystem::path& input, const std::filesystem::path& output,
                       const std::vector<std::string>& outputs, const std::string& what);
// InputError naming `output` if it lies inside one of the `outputs` of `folder` (another
// command's result, which `what` names): its next run would remove what is written there.
void CheckOutputOutside(const std::filesystem::path& output, const std::filesystem::path& folder,
                        const std::vector<std::string>& outputs, const std::string& what);

}  // namespace semfield

#pragma once
// Output files that are either completely written or not changed at all: the content goes to
// a temporary file in the same directory (so the final rename stays on one file system),
// which is flushed, checked, fsync'ed and then renamed over `path`. A reader therefore never
// sees a half-written file, and a failure leaves any previous file at `path` as it was.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>
#include <vector>

namespace imfphd {

// Calls `write` with a stream to the temporary file, then renames it into place, creating the
// folders on the way that are missing. If `write` throws, its exception propagates after the
// temporary (and any folder created for it) is removed. I/O failures throw
// std::runtime_error naming `path`. A new file gets mode 0666 minus the umask; an existing
// file keeps its permission bits.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write);

// Same, with the whole content given.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Throws std::runtime_error naming `path` when a file could not be written there: the path names
// no file, is a directory, has an ancestor that exists but is not a directory, or its nearest
// existing folder is not writable. Nothing is created. Lets a command fail before long work.
void check_output_file(const std::filesystem::path& path);

// The outputs of one command, replaced together or not at all. stage() writes a file's content to
// a temporary next to its target (creating missing folders), as write_file_atomically does but
// without the rename; commit() renames every staged file into place once all are written. Until
// commit(), every target is as it was; a StagedFiles destroyed without commit() (a failed stage,
// an exception) removes its temporaries and the folders it created. commit() checks every target
// again first, so it fails with nothing replaced unless a rename itself fails (only a concurrent
// change of the folder can cause that), which is reported naming the file.
class StagedFiles {
 public:
  StagedFiles() = default;
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;

  // Throws std::runtime_error naming `path` (check_output_file's reasons, an I/O failure, or a
  // target staged twice); a throwing `write` propagates. Either way nothing else staged is lost.
  void stage(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
  void stage(const std::filesystem::path& path, std::string_view content);

  // The targets staged so far, in staging order.
  std::vector<std::filesystem::path> targets() const;

  // Renames the staged files into place, in staging order; afterwards the set is empty.
  void commit();

 private:
  struct Entry {
    std::filesystem::path target;
    std::filesystem::path temporary;
  };
  std::vector<Entry> entries_;
  std::vector<std::filesystem::path> created_directories_;  // in creation order
};

}  // namespace imfphd

#include "imfphd/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace imfphd {
namespace {

namespace fs = std::filesystem;

fs::path folder_of(const fs::path& path) {
  return path.has_parent_path() ? path.parent_path() : fs::path(".");
}

[[noreturn]] void throw_io_error(const fs::path& path, const std::string& what, int error) {
  std::string message = "cannot write " + path.string() + ": " + what;
  if (error != 0) message += " (" + std::string(std::strerror(error)) + ")";
  throw std::runtime_error(message);
}

// Creates a fresh temporary next to `path`; the pid and a process-wide counter keep names of
// concurrent writers apart, and O_EXCL guarantees we never reuse someone else's file.
fs::path create_temporary(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  const fs::path directory = folder_of(path);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path candidate = directory / (path.filename().string() + ".tmp-" + std::to_string(::getpid()) +
                                            "-" + std::to_string(counter.fetch_add(1)));
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return candidate;
    }
    if (errno != EEXIST) throw_io_error(path, "cannot create temporary file " + candidate.string(), errno);
  }
  throw_io_error(path, "cannot find a free temporary file name", 0);
}

void fsync_path(const fs::path& file, const fs::path& path) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw_io_error(path, "cannot reopen temporary file for fsync", errno);
  const int result = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (result != 0) throw_io_error(path, "fsync failed", error);
}

// Makes the rename itself durable. Best effort: the new file is already in place, so a
// failure here must not be reported as if the write had not happened.
void fsync_directory(const fs::path& path) {
  const int fd = ::open(folder_of(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// A target may be missing or a regular file (or a link to one); renaming over a folder fails, and
// over a device, pipe or socket (say /dev/null) would replace that node with a plain file.
void check_target(const fs::path& path) {
  // "out/." and "out/.." name folders even where they do not exist yet.
  if (path.empty() || !path.has_filename() || path.filename() == "." || path.filename() == "..")
    throw_io_error(path, "path names no file", 0);
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    // Missing (here or on the way) is fine: the folders get created. Anything else, say a name
    // longer than the file system allows or a loop of links, would only fail later.
    if (errno != ENOENT && errno != ENOTDIR) throw_io_error(path, "cannot use the path", errno);
    return;
  }
  if (S_ISDIR(info.st_mode)) throw_io_error(path, "it is a directory", 0);
  if (!S_ISREG(info.st_mode)) throw_io_error(path, "it is not a regular file", 0);
}

// Writes `write`'s output to a fresh temporary next to `path`, fsync'ed, with `path`'s permission
// bits when it exists; returns the temporary. Removes it when anything fails.
fs::path write_temporary(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  struct stat existing {};
  const bool replaces = ::stat(path.c_str(), &existing) == 0;
  const fs::path temporary = create_temporary(path);
  try {
    {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      if (!out) throw_io_error(path, "cannot open temporary file " + temporary.string(), errno);
      write(out);
      out.flush();
      if (!out) throw_io_error(path, "write failed", errno);
      out.close();
      if (!out) throw_io_error(path, "close failed", errno);
    }
    // A replaced file keeps its permission bits (the temporary got 0666 minus the umask).
    if (replaces && ::chmod(temporary.c_str(), existing.st_mode & 07777) != 0) {
      throw_io_error(path, "cannot set permissions", errno);
    }
    fsync_path(temporary, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  return temporary;
}

}  // namespace

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  // One staged file: missing folders are created (and removed again if the write fails), as for
  // a command's several outputs, so every command's --out may name a folder yet to be made.
  StagedFiles staged;
  staged.stage(path, write);
  staged.commit();
}

void write_file_atomically(const fs::path& path, std::string_view content) {
  write_file_atomically(path, [content](std::ostream& out) {
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
  });
}

void check_output_file(const fs::path& path) {
  check_target(path);
  // The nearest folder that exists must be a folder we can create entries in; the ones below it
  // get created. access() cannot tell (root passes it even on /proc or a read-only mount), so a
  // probe file is created there and removed at once.
  fs::path folder = folder_of(path);
  for (;;) {
    struct stat info {};
    if (::stat(folder.c_str(), &info) == 0) {
      if (!S_ISDIR(info.st_mode)) throw_io_error(path, folder.string() + " is not a directory", 0);
      if (::access(folder.c_str(), W_OK | X_OK) != 0)
        throw_io_error(path, "cannot write into " + folder.string(), errno);
      const fs::path probe = folder / (".imfphd-probe-" + std::to_string(::getpid()));
      const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
      if (fd < 0 && errno != EEXIST) throw_io_error(path, "cannot create files in " + folder.string(), errno);
      if (fd >= 0) {
        ::close(fd);
        ::unlink(probe.c_str());
      }
      return;
    }
    if (errno != ENOENT && errno != ENOTDIR)
      throw_io_error(path, "cannot use the folder " + folder.string(), errno);
    if (!folder.has_parent_path() || folder.parent_path() == folder) return;
    folder = folder.parent_path();
  }
}

StagedFiles::~StagedFiles() {
  std::error_code ignored;
  for (const Entry& entry : entries_) fs::remove(entry.temporary, ignored);
  // Only the folders left empty go (fs::remove does not remove a folder that holds anything).
  for (auto it = created_directories_.rbegin(); it != created_directories_.rend(); ++it)
    fs::remove(*it, ignored);
}

void StagedFiles::stage(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  for (const Entry& entry : entries_)
    if (entry.target.lexically_normal() == path.lexically_normal())
      throw_io_error(path, "it is staged twice", 0);
  check_output_file(path);
  std::vector<fs::path> missing;
  for (fs::path folder = folder_of(path); !fs::exists(folder); folder = folder_of(folder)) {
    missing.push_back(folder);
    if (!folder.has_parent_path()) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0777) != 0 && errno != EEXIST)
      throw_io_error(path, "cannot create directory " + it->string(), errno);
    created_directories_.push_back(*it);
  }
  entries_.push_back({path, write_temporary(path, write)});
}

void StagedFiles::stage(const fs::path& path, std::string_view content) {
  stage(path, [content](std::ostream& out) {
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
  });
}

std::vector<fs::path> StagedFiles::targets() const {
  std::vector<fs::path> out;
  out.reserve(entries_.size());
  for (const Entry& entry : entries_) out.push_back(entry.target);
  return out;
}

void StagedFiles::commit() {
  for (const Entry& entry : entries_) check_target(entry.target);
  std::vector<fs::path> folders;
  for (Entry& entry : entries_) {
    if (::rename(entry.temporary.c_str(), entry.target.c_str()) != 0)
      throw_io_error(entry.target, "rename failed", errno);
    entry.temporary.clear();
    const fs::path folder = folder_of(entry.target);
    if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
  }
  for (const fs::path& folder : folders) fsync_directory(folder / "x");
  entries_.clear();
  created_directories_.clear();
}

}  // namespace imfphd

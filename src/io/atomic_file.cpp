#include "imfphd/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace imfphd {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void throw_io_error(const fs::path& path, const std::string& what, int error) {
  std::string message = "cannot write " + path.string() + ": " + what;
  if (error != 0) message += " (" + std::string(std::strerror(error)) + ")";
  throw std::runtime_error(message);
}

// Creates a fresh temporary next to `path`; the pid and a process-wide counter keep names of
// concurrent writers apart, and O_EXCL guarantees we never reuse someone else's file.
fs::path create_temporary(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  const fs::path directory = path.has_parent_path() ? path.parent_path() : fs::path(".");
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
  const fs::path directory = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_file_atomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  if (!path.has_filename()) throw_io_error(path, "path names no file", 0);
  struct stat existing {};
  const bool replaces = ::stat(path.c_str(), &existing) == 0;
  if (replaces && S_ISDIR(existing.st_mode)) throw_io_error(path, "it is a directory", 0);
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
    if (::rename(temporary.c_str(), path.c_str()) != 0) throw_io_error(path, "rename failed", errno);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  fsync_directory(path);
}

void write_file_atomically(const fs::path& path, std::string_view content) {
  write_file_atomically(path, [content](std::ostream& out) {
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
  });
}

}  // namespace imfphd

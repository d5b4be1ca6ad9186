#pragma once
// Output files that are either completely written or not changed at all: the content goes to
// a temporary file in the same directory (so the final rename stays on one file system),
// which is flushed, checked, fsync'ed and then renamed over `path`. A reader therefore never
// sees a half-written file, and a failure leaves any previous file at `path` as it was.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string_view>

namespace imfphd {

// Calls `write` with a stream to the temporary file, then renames it into place. If `write`
// throws, its exception propagates after the temporary is removed. I/O failures throw
// std::runtime_error naming `path`. A new file gets mode 0666 minus the umask; an existing
// file keeps its permission bits.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write);

// Same, with the whole content given.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace imfphd

// The tools' file access: every failure comes back as a message with the path and the reason
// (docs/scenarios.md, "Exit codes"), never as an exception and never unnoticed. The filesystem
// calls use their std::error_code overloads (the throwing ones end the program with
// std::terminate when main does not catch), and a written file is checked after it is flushed
// and closed, since a full disk shows only when the buffer reaches it.
//
// Used by heli-sim and heli-replay; standard library and POSIX only (heli-replay links neither
// nlohmann_json nor the src/ include path: it includes this file by its relative path).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <ostream>
#include <string>
#include <system_error>

#include <unistd.h>

namespace helicontrol::tool {

/// The text of errno value `saved`, or `fallback` when the failing call left errno at 0 (the C++
/// streams do not promise to set it; on Linux the underlying open/write do).
inline std::string errno_reason(int saved, const char* fallback) {
  return saved != 0 ? std::string(std::strerror(saved)) : std::string(fallback);
}

/// Reads the whole file at `path` into *text. On failure returns false with the reason (e.g.
/// "No such file or directory", "Is a directory") in *reason; the caller names the path.
inline bool read_text_file(const std::string& path, std::string* text, std::string* reason) {
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    *reason = errno_reason(errno, "cannot open the file");
    return false;
  }
  text->clear();
  char buffer[1 << 16];
  std::size_t n = 0;
  errno = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) text->append(buffer, n);
  // A directory opens for reading on Linux; its read fails (EISDIR), so ferror covers it.
  const bool failed = std::ferror(f) != 0;
  const int saved = errno;
  std::fclose(f);
  if (failed) *reason = errno_reason(saved, "read error");
  return !failed;
}

/// Makes `dir` (with its parents) a directory the command can write its files into, before the
/// command computes anything: a bad --out costs no flight. On failure returns false with
/// "output directory DIR: REASON" in *error.
inline bool prepare_output_directory(const std::string& dir, std::string* error) {
  namespace fs = std::filesystem;
  const std::string what = "output directory " + (dir.empty() ? std::string("\"\"") : dir) + ": ";
  if (dir.empty()) {
    *error = what + "empty path";
    return false;
  }
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);  // a missing path reads as not_found
  if (fs::exists(status) && !fs::is_directory(status)) {
    *error = what + "exists and is not a directory";
    return false;
  }
  if (!fs::exists(status)) {
    fs::create_directories(dir, ec);
    if (ec) {
      *error = what + "cannot create it: " + ec.message();
      return false;
    }
  }
  // W_OK | X_OK: a file can be created in it. Root passes this on any mode bits, and root's writes
  // do succeed there; a read-only file system fails it for everyone (EROFS).
  errno = 0;
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    *error = what + "not writable: " + errno_reason(errno, "access refused");
    return false;
  }
  return true;
}

/// Checks, without creating or truncating it, that the file `path` can be opened for writing:
/// for an output named on the command line (tune --write-header) before the long computation
/// whose result goes into it. On failure returns false with "cannot write PATH: REASON".
inline bool check_output_file(const std::string& path, std::string* error) {
  namespace fs = std::filesystem;
  const std::string what = "cannot write " + (path.empty() ? std::string("\"\"") : path) + ": ";
  if (path.empty()) {
    *error = what + "empty path";
    return false;
  }
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (fs::is_directory(status)) {
    *error = what + "it is a directory";
    return false;
  }
  if (fs::exists(status)) {
    if (::access(path.c_str(), W_OK) != 0) {
      *error = what + errno_reason(errno, "access refused");
      return false;
    }
    return true;
  }
  const fs::path parent = fs::path(path).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  const fs::file_status dir_status = fs::status(dir, ec);
  if (!fs::is_directory(dir_status)) {
    *error = what + dir + (fs::exists(dir_status) ? " is not a directory" : " does not exist");
    return false;
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    *error = what + errno_reason(errno, "access refused");
    return false;
  }
  return true;
}

/// Writes the file `path` (created or truncated) with `write`, then flushes and closes it and
/// checks the stream: a failed open, a failed write part way (a full disk, /dev/full) and a
/// failed close all return false with "cannot write PATH: REASON" in *error. The bytes are those
/// `write` puts on a default std::ofstream.
inline bool write_file(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                       std::string* error) {
  const auto failed = [&](int saved, const char* fallback) {
    *error = "cannot write " + path.string() + ": " + errno_reason(saved, fallback);
    return false;
  };
  errno = 0;
  std::ofstream o(path);
  if (!o) return failed(errno, "cannot open the file");
  errno = 0;
  write(o);
  if (!o) return failed(errno, "write error");
  // Each step resets errno first, so that the reason is that step's own.
  errno = 0;
  o.flush();
  if (!o) return failed(errno, "write error");
  errno = 0;
  o.close();
  if (o.fail()) return failed(errno, "error on close");
  return true;
}

/// write_file with the whole contents at hand.
inline bool write_file(const std::filesystem::path& path, const std::string& contents, std::string* error) {
  return write_file(path, [&](std::ostream& o) { o << contents; }, error);
}

}  // namespace helicontrol::tool

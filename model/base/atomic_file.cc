#include "model/base/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <mutex>
#include <regex>
#include <system_error>
#include <vector>

#include "model/base/error.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

fs::path parentDir(const fs::path& path) {
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw inputError(path.string(), 0, "output directory does not exist");
  return parent;
}

bool processGone(long pid) {
  return pid > 0 && kill(pid_t(pid), 0) != 0 && errno == ESRCH;
}

// Writes all of bytes to fd; false on an error (errno set).
bool writeAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    bytes.remove_prefix(size_t(n));
  }
  return true;
}

[[noreturn]] void failWrite(const fs::path& path, int error) {
  throw inputError(path.string(), 0,
                   "cannot write file: " + std::generic_category().message(error));
}

}  // namespace

fs::path atomicTempPath(const fs::path& path) {
  // The extension stays last so writers that pick a format by suffix still can.
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  return parent / ("." + path.stem().string() + ".tmp" + std::to_string(getpid()) +
                   path.extension().string());
}

int removeStaleTemps(const fs::path& dir) {
  static const std::regex temp(R"(\..+\.tmp([0-9]{1,9})(\.[^.]*)?)");
  int removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::smatch m;
    const std::string name = it->path().filename().string();
    if (!std::regex_match(name, m, temp) || !processGone(std::stol(m[1].str()))) continue;
    std::error_code ignored;
    if (fs::remove_all(it->path(), ignored) > 0) ++removed;
  }
  return removed;
}

namespace {

struct RunOutputs {
  std::mutex mutex;
  std::vector<fs::path> files, folders;  // in the order made
};

RunOutputs& runOutputs() {
  static RunOutputs outputs;
  return outputs;
}

}  // namespace

void makeOutputDirectories(const fs::path& dir) {
  std::vector<fs::path> made;  // the missing ancestors, outermost first
  for (fs::path p = fs::absolute(dir).lexically_normal(); !p.empty() && !fs::exists(p);
       p = p.parent_path()) {
    made.insert(made.begin(), p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir);
  RunOutputs& run = runOutputs();
  const std::lock_guard lock(run.mutex);
  run.folders.insert(run.folders.end(), made.begin(), made.end());
}

void noteRunOutput(const fs::path& path) {
  RunOutputs& run = runOutputs();
  const std::lock_guard lock(run.mutex);
  run.files.push_back(fs::absolute(path));
}

void discardRunOutputs() {
  RunOutputs& run = runOutputs();
  const std::lock_guard lock(run.mutex);
  std::error_code ignored;
  for (auto it = run.files.rbegin(); it != run.files.rend(); ++it) fs::remove_all(*it, ignored);
  for (auto it = run.folders.rbegin(); it != run.folders.rend(); ++it)
    if (fs::is_empty(*it, ignored)) fs::remove(*it, ignored);
  run.files.clear();
  run.folders.clear();
}

void writeAtomically(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  removeStaleTemps(parentDir(path));
  const fs::path tmp = atomicTempPath(path);
  try {
    write(tmp);
    if (!fs::exists(tmp)) throw std::runtime_error(path.string() + ": writer produced no file");
    fs::rename(tmp, path);
    noteRunOutput(path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void writeBytesAtomically(const fs::path& path, std::string_view bytes) {
  const fs::path parent = parentDir(path);
  auto namedTemp = [&] {  // where O_TMPFILE or /proc is missing; reports the real errors
    writeAtomically(path, [&](const fs::path& tmp) {
      errno = 0;
      std::ofstream out(tmp, std::ios::binary);
      out.write(bytes.data(), std::streamsize(bytes.size()));
      out.close();
      if (!out) failWrite(path, errno ? errno : EIO);  // errno: the open or write that failed
    });
  };
  const int fd = ::open(parent.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
  // No permission, a read-only or full file system: say so. Anything else
  // (no O_TMPFILE on this file system): a named temp.
  if (fd < 0 &&
      (errno == EACCES || errno == EPERM || errno == EROFS || errno == ENOSPC || errno == EDQUOT))
    failWrite(path, errno);
  if (fd < 0) return namedTemp();
  if (!writeAll(fd, bytes)) {
    const int error = errno;
    ::close(fd);
    failWrite(path, error);  // e.g. ENOSPC: nothing was linked in
  }
  removeStaleTemps(parent);
  // linkat cannot replace a file: link under the temp name, rename over the target.
  const fs::path tmp = atomicTempPath(path);
  const std::string self = "/proc/self/fd/" + std::to_string(fd);
  std::error_code ignored;
  fs::remove(tmp, ignored);
  const int linked = ::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW);
  ::close(fd);
  if (linked != 0) return namedTemp();
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ignored);
    throw fs::filesystem_error("cannot write", path, ec);
  }
  noteRunOutput(path);
}

void writeTextAtomically(const fs::path& path, const std::string& text) {
  writeBytesAtomically(path, text);
}

}  // namespace endoguide

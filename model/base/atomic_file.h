#pragma once
// Results are written atomically, so a failed or killed run (even SIGKILL)
// never leaves a half-written file under the target's name:
//  - bytes we produce ourselves (writeBytesAtomically, writeTextAtomically)
//    go to an unnamed O_TMPFILE in the target's directory, which is linked
//    in and renamed over the target only once complete: a killed run leaves
//    nothing (or, in the microseconds between link and rename, a temp file
//    named as below);
//  - writers that need a path (PDF, video, VTK) write to a temp file beside
//    the target, named ".<stem>.tmp<pid><ext>", renamed over the target when
//    complete. SIGKILL leaves it behind; the next atomic write into that
//    directory removes every such file whose process is gone.
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace endoguide {

// Calls write(tmpPath), then renames tmpPath to path. On any exception the
// temporary file is removed and the exception passes on.
void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& tmpPath)>& write);

// Writes bytes to path atomically (O_TMPFILE + linkat where the file system
// has it, else a named temp file as writeAtomically).
void writeBytesAtomically(const std::filesystem::path& path, std::string_view bytes);
void writeTextAtomically(const std::filesystem::path& path, const std::string& text);

// The temp name of `path` for this process: dir/.<stem>.tmp<pid><ext>.
std::filesystem::path atomicTempPath(const std::filesystem::path& path);

// A run's outputs, so a run that fails (exit 2, or an internal error) can
// take back what it wrote, leaving the folders as they were before it:
// every file renamed into place above and every folder made here is
// remembered (thread-safe).
void makeOutputDirectories(const std::filesystem::path& dir);  // create_directories, remembered
void noteRunOutput(const std::filesystem::path& path);         // a file or folder renamed in place
// Removes the run's files and then its folders if they are empty; newest first.
void discardRunOutputs();

// Removes dir's temp files and folders (".<name>.tmp<pid>[.ext]") whose
// process no longer runs: what SIGKILLed runs left. Returns how many.
int removeStaleTemps(const std::filesystem::path& dir);

}  // namespace endoguide

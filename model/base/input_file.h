#pragma once
// Input files the user names are looked at before they are opened: opening a
// FIFO blocks until someone writes to it (a hang), a device never ends and a
// folder is not a file.
#include <string>

namespace endoguide {

// InputError naming the path unless it is an existing regular file (symbolic
// links followed): "file not found", "a folder, not a file", "not a regular
// file (a FIFO, socket or device)".
void checkInputFile(const std::string& path);

// True for an existing regular file (no error): for probes such as "is this a
// branch table?".
bool isRegularFile(const std::string& path);

}  // namespace endoguide

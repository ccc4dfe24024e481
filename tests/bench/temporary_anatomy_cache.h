#pragma once
// An anatomy cache of the benchmark's own (a fresh folder under the temp
// directory, named after `name` and the process), on while it lives, removed
// with it.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "model/scenario/anatomy_cache.h"

namespace endoguide {

struct TemporaryAnatomyCache {
  std::filesystem::path dir;  // the cache's folder
  explicit TemporaryAnatomyCache(const std::string& name)
      : dir(std::filesystem::temp_directory_path() /
            ("endoguide-" + name + "-" + std::to_string(getpid()))) {
    std::filesystem::remove_all(dir);
    AnatomyCacheSettings s;
    s.enabled = true;
    s.dir = dir;
    setAnatomyCache(s);
  }
  ~TemporaryAnatomyCache() {
    setAnatomyCache({});
    std::filesystem::remove_all(dir);
  }
  TemporaryAnatomyCache(const TemporaryAnatomyCache&) = delete;
  TemporaryAnatomyCache& operator=(const TemporaryAnatomyCache&) = delete;
};

}  // namespace endoguide

// The command line's allocator: jemalloc (app/CMakeLists.txt; glibc's malloc in the sanitizer
// builds, whose own allocators replace it), its arenas on transparent huge pages.
//
// Why: a page fault costs ~17 us on this class of VM (a 64 MB first touch: 270 ms in 4 KB
// pages, 6 ms in 2 MB ones), and a plan touches ~300 MB (the anatomy and render caches, the
// scans, llvmpipe's buffers). The demo took 48k faults and ~0.45 s of its ~2 s of CPU in
// them; with these options ~13k. Debian's THP setting is "madvise": jemalloc advises its own
// extents (thp:always), nothing else changes. MALLOC_CONF, when set, is read after this.
extern "C" {
// NOLINTNEXTLINE: jemalloc's documented global (man jemalloc, TUNING).
const char* malloc_conf = "thp:always,metadata_thp:auto";
}

#pragma once
// Atomic output: files are written to hidden temporaries beside their final names and renamed
// into place together, so a failed run leaves no partial output behind (and no temporaries).
//
//   Staging staging;
//   staging.stage_text(dir / "a.json", json_text(doc));
//   staging.stage_text(dir / "a.csv", csv);
//   stage_pngs(staging, {dir / "a.png"}, script);  // gnuplot.hpp: PNGs written by gnuplot
//   const auto written = staging.commit();         // all or nothing
//
// Errors are std::runtime_error naming the final file ("cannot write <file>: <reason>").
#include <sys/types.h>

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace spinvar {

class Staging {
 public:
  Staging();
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;
  // Removes every temporary not committed.
  ~Staging();

  // Creates an empty temporary beside `final` (".<name>.tmp-XXXXXX", with the permissions a plain
  // open() would give under the umask) for another program to write, and returns its path. The
  // parent directory must exist.
  std::filesystem::path reserve(const std::filesystem::path& final);

  // Writes `contents` to a new temporary beside `final` and flushes it to disk.
  void stage_text(const std::filesystem::path& final, std::string_view contents);

  // Checks that the reserved temporary `tmp`, written by `writer` (named in the error), starts
  // with `signature` (e.g. the PNG magic) and flushes it to disk.
  void seal(const std::filesystem::path& tmp, std::string_view signature,
            const std::string& writer);

  // Renames every staged file onto its final name, in the order staged, syncs the directories
  // and returns the final names. If a rename fails, the files already renamed by this commit are
  // removed again (an older file they replaced is gone with them), so the directory never holds
  // a mix of this run's files and an older run's; the error names the file that failed.
  std::vector<std::filesystem::path> commit();

  // Files staged and not yet committed.
  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::filesystem::path tmp, final;
  };
  int create(const std::filesystem::path& final);
  const Entry& entry(const std::filesystem::path& tmp) const;
  void discard() noexcept;

  std::vector<Entry> entries_;
  mode_t mode_;
};

// An exclusive lock on DIR (flock on the folder's own descriptor), held by a report writer from its
// first commit to its last, so that two runs writing the same folder at once do not interleave
// their sets of files. Blocks until the lock is free; throws std::runtime_error naming the folder.
class DirectoryLock {
 public:
  explicit DirectoryLock(const std::filesystem::path& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Writes to a temporary file beside `path`, fsyncs and closes it, then renames it over `path`.
// The parent directory must exist. Throws std::runtime_error naming `path`; on failure the old
// file (if any) is untouched and no temporary remains.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace spinvar

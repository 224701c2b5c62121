#include "spinvar/io/staging.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace spinvar {
namespace {

namespace fs = std::filesystem;

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

mode_t creation_mode() {
  // mkstemp creates 0600; give the final files what open(0666) would under the umask. The
  // umask is read from /proc because umask() can only be read by setting it, which races with
  // other threads creating files.
  mode_t mask = 022;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("Umask:", 0) == 0) {
      mask = static_cast<mode_t>(std::strtoul(line.c_str() + 6, nullptr, 8));
      break;
    }
  return static_cast<mode_t>(0666 & ~mask);
}

void write_all(int fd, std::string_view data) {
  while (!data.empty()) {
    ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::system_error(errno, std::generic_category());
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
}

void fsync_directory(const fs::path& dir) {
  // Best effort: makes the renames durable; there is nothing to undo if it fails.
  int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

Staging::Staging() : mode_(creation_mode()) {}

Staging::~Staging() { discard(); }

fs::path Staging::reserve(const fs::path& final) {
  int fd = create(final);
  ::close(fd);
  return entries_.back().tmp;
}

void Staging::stage_text(const fs::path& final, std::string_view contents) {
  int fd = create(final);
  try {
    write_all(fd, contents);
    if (::fsync(fd) != 0) throw std::system_error(errno, std::generic_category());
  } catch (const std::system_error& e) {
    ::close(fd);
    throw std::runtime_error("cannot write " + final.string() + ": " + e.code().message());
  }
  if (::close(fd) != 0)
    throw std::runtime_error("cannot write " + final.string() + ": " + errno_text(errno));
}

void Staging::seal(const fs::path& tmp, std::string_view signature, const std::string& writer) {
  const Entry& e = entry(tmp);
  int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw std::runtime_error("cannot read " + e.final.string() + ": " + errno_text(errno));
  std::string head(signature.size(), '\0');
  ssize_t n = ::read(fd, head.data(), head.size());
  bool ok = n == static_cast<ssize_t>(head.size()) && head == signature;
  int sync_err = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  if (!ok) throw std::runtime_error(writer + " did not write " + e.final.string());
  if (sync_err != 0)
    throw std::runtime_error("cannot write " + e.final.string() + ": " + errno_text(sync_err));
}

std::vector<fs::path> Staging::commit() {
  std::vector<fs::path> done;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    std::error_code ec;
    fs::rename(entries_[i].tmp, entries_[i].final, ec);
    if (ec) {
      // Roll back so that the set stays all-or-nothing: the files already renamed are new,
      // so removing them leaves no mix of this run and an older one.
      for (std::size_t j = 0; j < i; ++j) fs::remove(entries_[j].final, ec);
      const std::string name = entries_[i].final.string();
      entries_.erase(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(i));
      throw std::runtime_error("cannot write " + name + ": " + ec.message());
    }
    done.push_back(entries_[i].final);
  }
  std::vector<fs::path> dirs;
  for (const auto& e : entries_)
    if (std::find(dirs.begin(), dirs.end(), e.final.parent_path()) == dirs.end())
      dirs.push_back(e.final.parent_path());
  for (const auto& d : dirs) fsync_directory(d);
  entries_.clear();
  return done;
}

int Staging::create(const fs::path& final) {
  // Hidden and beside the target, so that the rename stays on one file system.
  std::string name = ".";
  name += final.filename().string();
  name += ".tmp-XXXXXX";
  fs::path tmpl = final.parent_path() / name;
  std::string buf = tmpl.string();
  int fd = ::mkostemp(buf.data(), O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot write " + final.string() + ": " + errno_text(errno));
  entries_.push_back({fs::path(buf), final});
  if (::fchmod(fd, mode_) != 0) {
    int err = errno;
    ::close(fd);
    throw std::runtime_error("cannot write " + final.string() + ": " + errno_text(err));
  }
  return fd;
}

const Staging::Entry& Staging::entry(const fs::path& tmp) const {
  for (const auto& e : entries_)
    if (e.tmp == tmp) return e;
  throw std::logic_error("not a staged file: " + tmp.string());
}

void Staging::discard() noexcept {
  for (const auto& e : entries_) ::unlink(e.tmp.c_str());
  entries_.clear();
}

void write_file_atomically(const fs::path& path, std::string_view contents) {
  Staging staging;
  staging.stage_text(path, contents);
  staging.commit();
}

DirectoryLock::DirectoryLock(const fs::path& dir) {
  // The folder itself is locked (flock works on a directory's descriptor), so nothing is left
  // behind in it.
  fd_ = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot lock " + dir.string() + ": " + errno_text(errno));
  while (::flock(fd_, LOCK_EX) != 0) {
    if (errno == EINTR) continue;
    const int err = errno;
    ::close(fd_);
    throw std::runtime_error("cannot lock " + dir.string() + ": " + errno_text(err));
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the lock
}

}  // namespace spinvar

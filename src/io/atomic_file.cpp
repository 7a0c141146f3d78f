// Atomic output via POSIX open/write/fsync and std::filesystem::rename.
#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::io {
namespace {

constexpr std::size_t stream_buffer_bytes = std::size_t{1} << 16;

std::filesystem::path with_suffix(const std::filesystem::path& path, const char* suffix) {
  auto p = path;
  p += suffix;
  return p;
}

[[noreturn]] void throw_errno(std::string_view what, const std::filesystem::path& path, int err) {
  throw RuntimeError(fmt::format("cannot {} {}: {}", what, path.string(), std::strerror(err)));
}

// A temporary or streamed file is never written through a symbolic link (its target would be overwritten).
[[noreturn]] void throw_symlink(const std::filesystem::path& path) {
  throw RuntimeError(
      fmt::format("refusing to write {}: it is a symbolic link (sedem writes only regular files in a "
                  "run directory); remove it",
                  path.string()));
}

bool is_link(const std::filesystem::path& path) {
  std::error_code ec;
  return std::filesystem::is_symlink(std::filesystem::symlink_status(path, ec));
}

int open_for_writing(const std::filesystem::path& path) {
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0 && errno == ELOOP) throw_symlink(path);
  if (fd < 0) throw_errno("create", path, errno);
  return fd;
}

// Writes all of data, retrying short writes and EINTR; returns 0 or the errno of the failure.
int write_all(int fd, std::string_view data) {
  while (!data.empty()) {
    ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

// Makes the rename itself durable; a failure here loses nothing already on disk, so it is not reported.
void fsync_parent_directory(const std::filesystem::path& path) {
  auto dir = path.parent_path();
  int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Renames from onto to; on failure removes from if asked (a .part file is kept) and throws.
void rename_onto(const std::filesystem::path& from, const std::filesystem::path& to, bool remove_on_failure) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) {
    std::error_code ignored;
    if (remove_on_failure) std::filesystem::remove(from, ignored);
    throw RuntimeError(fmt::format("cannot rename {} to {}: {}", from.string(), to.string(), ec.message()));
  }
  fsync_parent_directory(to);
}

}  // namespace

std::uint64_t fnv1a(std::string_view data, std::uint64_t hash) {
  for (unsigned char c : data) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

std::uint64_t verify_stream(const std::filesystem::path& path, std::uint64_t bytes,
                            std::optional<std::uint64_t> expected) {
  const auto part = with_suffix(path, ".part");
  if (is_link(part)) throw_symlink(part);
  std::error_code ec;
  const bool use_part = std::filesystem::exists(part, ec);
  const auto file = use_part ? part : path;
  if (is_link(file)) throw_symlink(file);
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0)
    throw RuntimeError(fmt::format("cannot resume: {} (or {}) is missing: {}", part.string(), path.filename().string(),
                                   std::strerror(errno)));
  std::uint64_t hash = kFnvOffset, done = 0;
  std::string buffer(stream_buffer_bytes, '\0');
  while (done < bytes) {
    const ssize_t n = ::read(fd, buffer.data(), std::min<std::uint64_t>(buffer.size(), bytes - done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    hash = fnv1a(std::string_view(buffer.data(), static_cast<std::size_t>(n)), hash);
    done += static_cast<std::uint64_t>(n);
  }
  ::close(fd);
  if (done < bytes)
    throw RuntimeError(
        fmt::format("cannot resume {}: it holds {} bytes, the checkpoint expects {}", file.string(), done, bytes));
  if (expected && *expected != hash)
    throw RuntimeError(
        fmt::format("cannot resume {}: its first {} bytes differ from what the checkpoint recorded "
                    "(checksum {:016x}, expected {:016x}); the file was changed after it was written",
                    file.string(), bytes, hash, *expected));
  return hash;
}

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  write_file_atomic_pieces(path, [content](const std::function<void(std::string_view)>& emit) { emit(content); });
}

void write_file_atomic_pieces(const std::filesystem::path& path,
                              const std::function<void(const std::function<void(std::string_view)>& emit)>& produce) {
  const auto tmp = with_suffix(path, ".tmp");
  int fd = open_for_writing(tmp);
  const char* what = "write";
  int err = 0;
  try {
    produce([&](std::string_view piece) {
      if (err == 0) err = write_all(fd, piece);
    });
  } catch (...) {
    ::close(fd);
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  if (err == 0 && ::fsync(fd) != 0) {
    what = "fsync";
    err = errno;
  }
  if (::close(fd) != 0 && err == 0) {
    what = "close";
    err = errno;
  }
  if (err != 0) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw_errno(what, tmp, err);
  }
  rename_onto(tmp, path, true);
}

void write_file_atomic_by(const std::filesystem::path& path,
                          const std::function<void(const std::filesystem::path& tmp)>& write) {
  const auto tmp = with_suffix(path, ".tmp");
  std::error_code ignored;
  std::filesystem::remove(tmp, ignored);  // a link is removed, not followed
  try {
    write(tmp);
  } catch (...) {
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) {
    const int err = errno;
    std::filesystem::remove(tmp, ignored);
    throw_errno("open", tmp, err);
  }
  const int err = ::fsync(fd) != 0 ? errno : 0;
  ::close(fd);
  if (err != 0) {
    std::filesystem::remove(tmp, ignored);
    throw_errno("fsync", tmp, err);
  }
  rename_onto(tmp, path, true);
}

AtomicStream::AtomicStream(std::filesystem::path path)
    : path_(std::move(path)), part_path_(with_suffix(path_, ".part")), fd_(open_for_writing(part_path_)) {
  buffer_.reserve(stream_buffer_bytes);
}

AtomicStream::AtomicStream(std::filesystem::path path, std::uint64_t resume_bytes, std::uint64_t resume_checksum)
    : path_(std::move(path)), part_path_(with_suffix(path_, ".part")), checksum_(resume_checksum) {
  std::error_code ec;
  if (is_link(part_path_)) throw_symlink(part_path_);
  if (!std::filesystem::exists(part_path_) && std::filesystem::exists(path_)) {
    if (is_link(path_)) throw_symlink(path_);
    std::filesystem::rename(path_, part_path_, ec);
  }
  if (ec) throw_errno("reopen", path_, ec.value());
  fd_ = ::open(part_path_.c_str(), O_WRONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd_ < 0 && errno == ELOOP) throw_symlink(part_path_);
  if (fd_ < 0) throw_errno("reopen", part_path_, errno);
  struct stat st {};
  if (::fstat(fd_, &st) != 0) throw_errno("stat", part_path_, errno);
  if (static_cast<std::uint64_t>(st.st_size) < resume_bytes)
    throw RuntimeError(fmt::format("cannot resume {}: it holds {} bytes, the checkpoint expects {}",
                                   part_path_.string(), st.st_size, resume_bytes));
  if (::ftruncate(fd_, static_cast<off_t>(resume_bytes)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0)
    throw_errno("truncate", part_path_, errno);
  written_ = resume_bytes;
  buffer_.reserve(stream_buffer_bytes);
}

AtomicStream::~AtomicStream() { close_quietly(); }

AtomicStream::AtomicStream(AtomicStream&& other) noexcept
    : path_(std::move(other.path_)),
      part_path_(std::move(other.part_path_)),
      buffer_(std::move(other.buffer_)),
      fd_(std::exchange(other.fd_, -1)),
      written_(other.written_),
      checksum_(other.checksum_),
      is_committed_(other.is_committed_) {}

AtomicStream& AtomicStream::operator=(AtomicStream&& other) noexcept {
  if (this != &other) {
    close_quietly();
    path_ = std::move(other.path_);
    part_path_ = std::move(other.part_path_);
    buffer_ = std::move(other.buffer_);
    fd_ = std::exchange(other.fd_, -1);
    written_ = other.written_;
    checksum_ = other.checksum_;
    is_committed_ = other.is_committed_;
  }
  return *this;
}

void AtomicStream::write(std::string_view text) {
  if (fd_ < 0) throw RuntimeError(fmt::format("cannot write {}: stream is closed", part_path_.string()));
  buffer_.append(text);
  checksum_ = fnv1a(text, checksum_);
  if (buffer_.size() >= stream_buffer_bytes) flush();
}

void AtomicStream::flush() {
  if (fd_ < 0) throw RuntimeError(fmt::format("cannot write {}: stream is closed", part_path_.string()));
  if (int err = write_all(fd_, buffer_); err != 0) throw_errno("write", part_path_, err);
  written_ += buffer_.size();
  buffer_.clear();
}

void AtomicStream::sync() {
  flush();
  if (::fsync(fd_) != 0) throw_errno("fsync", part_path_, errno);
}

void AtomicStream::commit() {
  flush();
  if (::fsync(fd_) != 0) throw_errno("fsync", part_path_, errno);
  int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) throw_errno("close", part_path_, errno);
  rename_onto(part_path_, path_, false);
  is_committed_ = true;
}

void AtomicStream::close_quietly() noexcept {
  if (fd_ < 0) return;
  write_all(fd_, buffer_);
  buffer_.clear();
  ::close(std::exchange(fd_, -1));
}

}  // namespace sedem::io

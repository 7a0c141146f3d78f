// Atomic output via POSIX open/write/fsync and std::filesystem::rename.
#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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

int open_for_writing(const std::filesystem::path& path) {
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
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

void write_file_atomic(const std::filesystem::path& path, std::string_view content) {
  const auto tmp = with_suffix(path, ".tmp");
  int fd = open_for_writing(tmp);
  const char* what = "write";
  int err = write_all(fd, content);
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

AtomicStream::AtomicStream(std::filesystem::path path)
    : path_(std::move(path)), part_path_(with_suffix(path_, ".part")), fd_(open_for_writing(part_path_)) {
  buffer_.reserve(stream_buffer_bytes);
}

AtomicStream::AtomicStream(std::filesystem::path path, std::uint64_t resume_bytes)
    : path_(std::move(path)), part_path_(with_suffix(path_, ".part")) {
  std::error_code ec;
  if (!std::filesystem::exists(part_path_) && std::filesystem::exists(path_))
    std::filesystem::rename(path_, part_path_, ec);
  if (ec) throw_errno("reopen", path_, ec.value());
  fd_ = ::open(part_path_.c_str(), O_WRONLY | O_CLOEXEC);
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
      is_committed_(other.is_committed_) {}

AtomicStream& AtomicStream::operator=(AtomicStream&& other) noexcept {
  if (this != &other) {
    close_quietly();
    path_ = std::move(other.path_);
    part_path_ = std::move(other.part_path_);
    buffer_ = std::move(other.buffer_);
    fd_ = std::exchange(other.fd_, -1);
    written_ = other.written_;
    is_committed_ = other.is_committed_;
  }
  return *this;
}

void AtomicStream::write(std::string_view text) {
  if (fd_ < 0) throw RuntimeError(fmt::format("cannot write {}: stream is closed", part_path_.string()));
  buffer_.append(text);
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

// Atomic output: each file is written beside its target under a temporary name, fsynced and renamed,
// so a result is never half-written under its final name.
#pragma once
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace sedem::io {

// Writes content to path + ".tmp", fsyncs it and renames it onto path. On failure removes the .tmp and
// throws RuntimeError naming the path and the system's reason.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

// The same for content produced in pieces: produce(emit) calls emit(piece) for each piece in order, and each is
// written as it comes, so that a large file never has to be held in memory whole.
void write_file_atomic_pieces(const std::filesystem::path& path,
                              const std::function<void(const std::function<void(std::string_view)>& emit)>& produce);

// The same for a file that a library writes itself: write(tmp) creates and fills path + ".tmp" (a file of that
// name, or a link, is removed first), then it is fsynced and renamed onto path. If write throws, the .tmp is
// removed and the exception passes on.
void write_file_atomic_by(const std::filesystem::path& path,
                          const std::function<void(const std::filesystem::path& tmp)>& write);

// 64-bit FNV-1a of `data`, continuing from `hash` (start with kFnvOffset): the checksum of a streamed file.
inline constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
std::uint64_t fnv1a(std::string_view data, std::uint64_t hash = kFnvOffset);

// Before a resumed stream is reopened: checks that path.part (or, when that is absent, the committed path) is a
// regular file (not a symbolic link) holding at least `bytes` bytes whose checksum is `expected` (not checked when
// empty: a checkpoint of format 2). Reads only; throws RuntimeError naming the file that disagrees. Returns the
// checksum of those bytes.
std::uint64_t verify_stream(const std::filesystem::path& path, std::uint64_t bytes,
                            std::optional<std::uint64_t> expected);

// A file written incrementally (timeseries, tracks) under path + ".part"; commit() fsyncs it and renames it onto
// path. Destroyed without commit(), the buffered text is flushed and the .part file stays, so a partial result
// never carries the final name. Errors throw RuntimeError naming the file.
class AtomicStream {
 public:
  explicit AtomicStream(std::filesystem::path path);
  // Continues a stream after `resume_bytes` bytes (a resumed run) whose checksum is `resume_checksum` (from
  // verify_stream): opens path.part, or renames a committed path back to .part, and cuts it to that length. Throws
  // RuntimeError if neither exists, either is a symbolic link, or it is shorter.
  AtomicStream(std::filesystem::path path, std::uint64_t resume_bytes, std::uint64_t resume_checksum);
  ~AtomicStream();
  AtomicStream(AtomicStream&& other) noexcept;
  AtomicStream& operator=(AtomicStream&& other) noexcept;
  AtomicStream(const AtomicStream&) = delete;
  AtomicStream& operator=(const AtomicStream&) = delete;

  void write(std::string_view text);  // buffered; reaches the .part file on flush() or when the buffer fills
  void flush();                       // hands the buffer to the OS (readable in .part), without fsync
  void sync();                        // flush and fsync (before a checkpoint records size())
  void commit();                      // flush, fsync, close, rename onto path(); no write after it
  std::uint64_t size() const { return written_ + buffer_.size(); }  // bytes in the stream so far
  std::uint64_t checksum() const { return checksum_; }              // fnv1a of those bytes

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& part_path() const { return part_path_; }
  bool is_committed() const { return is_committed_; }

 private:
  void close_quietly() noexcept;

  std::filesystem::path path_, part_path_;
  std::string buffer_;
  int fd_ = -1;
  std::uint64_t written_ = 0;  // bytes handed to the OS
  std::uint64_t checksum_ = kFnvOffset;
  bool is_committed_ = false;
};

}  // namespace sedem::io

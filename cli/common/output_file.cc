#include "cli/common/output_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <streambuf>

namespace mnemo::cli {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& path) {
  return "'" + path + "'";
}

[[noreturn]] void Throw(const std::string& option,
                        const std::string& path,
                        const std::string& problem) {
  throw FileError(fmt::format("{} {}: {}", option, Quote(path), problem));
}

// ---------------------------------------------------------------------------------------------
// Removing temporaries when a signal ends the process. The handler may only use
// async-signal-safe calls: it unlinks the registered paths (fixed buffers) and re-raises.

constexpr int kSlots = 8;
constexpr std::size_t kMaxPath = 4096;
std::array<std::array<char, kMaxPath>, kSlots> g_temp_paths{};
std::array<std::atomic<bool>, kSlots> g_temp_used{};
constexpr std::array<int, 4> kCleanupSignals = {SIGINT, SIGTERM, SIGHUP, SIGPIPE};

extern "C" void RemoveTemporariesAndReraise(int signal_number) {
  for (int i = 0; i < kSlots; ++i)
    if (g_temp_used[i].load()) unlink(g_temp_paths[i].data());
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

void InstallCleanupHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int s : kCleanupSignals) {
      struct sigaction old {};
      if (sigaction(s, nullptr, &old) != 0) continue;
      if (old.sa_handler != SIG_DFL) continue;  // keep an inherited "ignore" (nohup)
      struct sigaction action {};
      action.sa_handler = RemoveTemporariesAndReraise;
      sigemptyset(&action.sa_mask);
      sigaction(s, &action, nullptr);
    }
  });
}

int RegisterTemporary(const std::string& path) {
  if (path.size() >= kMaxPath) return -1;
  InstallCleanupHandlers();
  for (int i = 0; i < kSlots; ++i) {
    if (g_temp_used[i].load()) continue;
    std::memcpy(g_temp_paths[i].data(), path.c_str(), path.size() + 1);
    g_temp_used[i].store(true);
    return i;
  }
  return -1;  // more than kSlots outputs: still removed by the destructor, just not on a signal
}

void UnregisterTemporary(int slot) {
  if (slot >= 0) g_temp_used[slot].store(false);
}

// Follows symlinks one link at a time (a dangling link is written through, as the shell's `>`
// does). Returns the path of the file that will be written, which may not exist yet.
fs::path FollowLinks(const std::string& option, const std::string& given) {
  fs::path p = given;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st {};
    if (lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return fs::absolute(p);
    std::error_code ec;
    const fs::path link = fs::read_symlink(p, ec);
    if (ec) Throw(option, given, "cannot read the symbolic link: " + ec.message());
    p = link.is_absolute() ? link : fs::absolute(p).parent_path() / link;
  }
  Throw(option, given, "too many levels of symbolic links");
}

int OpenTemporary(const fs::path& real, std::string* temp_path, int* error) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path temp =
        real.parent_path() / fmt::format(".{}.tmp-{}-{}", real.filename().string(),
                                         static_cast<long>(getpid()), counter.fetch_add(1));
    const int fd = open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      *temp_path = temp.string();
      return fd;
    }
    if (errno != EEXIST) break;
  }
  *error = errno;
  return -1;
}

// Writes all of [data, data + size) to fd; returns 0 or the errno of the failure.
int WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

}  // namespace

// A streambuf over a file descriptor that remembers the errno of the first failed write.
class OutputFile::Buffer : public std::streambuf {
 public:
  explicit Buffer(int fd) : fd_(fd) { setp(buffer_.data(), buffer_.data() + buffer_.size()); }
  int error() const { return error_; }

 protected:
  int_type overflow(int_type c) override {
    if (Drain() != 0) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return Drain(); }

 private:
  int Drain() {
    if (error_ != 0) return -1;
    const std::size_t n = static_cast<std::size_t>(pptr() - pbase());
    if (n > 0) error_ = WriteAll(fd_, pbase(), n);
    setp(buffer_.data(), buffer_.data() + buffer_.size());
    return error_ == 0 ? 0 : -1;
  }

  int fd_;
  int error_ = 0;
  std::array<char, 1 << 16> buffer_{};
};

namespace {

OutputFile::Buffer* g_stdout_buffer = nullptr;

int StandardOutputError() {
  return g_stdout_buffer != nullptr ? g_stdout_buffer->error() : 0;
}

}  // namespace

void UseCheckedStandardOutput() {
  // std::cout outlives every function-local static (the iostreams' own ios_base::Init is destroyed
  // last and flushes std::cout), so the buffer must hand std::cout its original streambuf back
  // before it is destroyed; a dangling rdbuf crashed at exit (found by the ASan pass).
  struct CheckedStdout {
    OutputFile::Buffer buffer{STDOUT_FILENO};
    std::streambuf* original = nullptr;
    ~CheckedStdout() {
      std::cout.flush();
      std::cout.rdbuf(original);
      g_stdout_buffer = nullptr;
    }
  };
  static CheckedStdout checked;
  if (g_stdout_buffer == &checked.buffer) return;  // already in place
  g_stdout_buffer = &checked.buffer;
  checked.original = std::cout.rdbuf(&checked.buffer);
}

std::optional<FileId> IdentifyFile(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return std::nullopt;
  return FileId{st.st_dev, st.st_ino};
}

OutputTarget ResolveOutput(const std::string& option, const std::string& path) {
  OutputTarget t;
  t.option = option;
  t.path = path;
  if (path.empty()) Throw(option, path, "empty path (use '-' for standard output)");
  if (path == "-") {
    t.mode = OutputMode::kStdout;
    t.real_path = path;
    return t;
  }
  const fs::path real = FollowLinks(option, path);
  t.real_path = real.string();
  struct stat st {};
  if (stat(real.c_str(), &st) == 0) {
    t.id = FileId{st.st_dev, st.st_ino};
    if (S_ISDIR(st.st_mode)) Throw(option, path, "is a directory");
    if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      t.mode = OutputMode::kDirect;
      return t;
    }
    if (S_ISBLK(st.st_mode)) Throw(option, path, "is a block device; refusing to write to it");
    if (!S_ISREG(st.st_mode)) Throw(option, path, "is not a regular file, a device or a FIFO");
    if (access(real.c_str(), W_OK) != 0)
      Throw(option, path, fmt::format("not writable: {}", std::strerror(errno)));
    t.mode = OutputMode::kAtomic;
    return t;
  }
  if (errno != ENOENT) Throw(option, path, std::strerror(errno));
  // A new file: its directory must exist and be writable.
  const fs::path parent = real.parent_path();
  struct stat dir {};
  if (stat(parent.c_str(), &dir) != 0)
    Throw(option, path,
          fmt::format("cannot create: directory {}: {}", Quote(parent.string()),
                      std::strerror(errno)));
  if (!S_ISDIR(dir.st_mode))
    Throw(option, path,
          fmt::format("cannot create: {} is not a directory", Quote(parent.string())));
  t.mode = OutputMode::kAtomic;
  return t;
}

void RequireDistinct(const OutputTarget& a, const OutputTarget& b) {
  if (a.mode == OutputMode::kStdout || b.mode == OutputMode::kStdout) return;
  const bool same = (a.id && b.id) ? *a.id == *b.id : a.real_path == b.real_path;
  if (!same) return;
  struct stat st {};
  if (stat(a.real_path.c_str(), &st) == 0 && S_ISCHR(st.st_mode)) return;
  throw FileError(fmt::format("{} {} and {} {} name the same file; give two different files",
                              a.option, Quote(a.path), b.option, Quote(b.path)));
}

OutputFile::OutputFile(const OutputTarget& target) : target_(target) {
  if (target_.mode == OutputMode::kStdout) return;
  if (target_.mode == OutputMode::kDirect) {
    // No O_CREAT, no O_TRUNC: the device or FIFO is written as it is. Opening a FIFO waits for
    // its reader.
    do {
      fd_ = open(target_.real_path.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    } while (fd_ < 0 && errno == EINTR);
    if (fd_ < 0) Throw("cannot open", errno);
  } else {
    int error = 0;
    fd_ = OpenTemporary(fs::path(target_.real_path), &temp_path_, &error);
    if (fd_ < 0)
      Throw(fmt::format("cannot create a temporary file in {}",
                        Quote(fs::path(target_.real_path).parent_path().string())),
            error);
    slot_ = RegisterTemporary(temp_path_);
    // The replaced file keeps its permissions (and, when we may, its owner).
    struct stat st {};
    if (stat(target_.real_path.c_str(), &st) == 0) {
      fchmod(fd_, st.st_mode & 07777);
      if (fchown(fd_, st.st_uid, st.st_gid) != 0) {
        // Not permitted for an ordinary user on someone else's file: the new file is ours.
      }
    }
  }
  buffer_ = std::make_unique<Buffer>(fd_);
  stream_ = std::make_unique<std::ostream>(buffer_.get());
}

OutputFile::~OutputFile() {
  if (committed_) return;
  stream_.reset();
  buffer_.reset();
  if (fd_ >= 0) close(fd_);
  if (!temp_path_.empty()) unlink(temp_path_.c_str());
  UnregisterTemporary(slot_);
}

std::ostream& OutputFile::stream() {
  return stream_ ? *stream_ : std::cout;
}

bool OutputFile::good() const {
  if (!stream_) return static_cast<bool>(std::cout);
  return buffer_->error() == 0 && static_cast<bool>(*stream_);
}

void OutputFile::Throw(const std::string& what, int error) const {
  cli::Throw(target_.option, target_.path,
             error != 0 ? fmt::format("{}: {}", what, std::strerror(error)) : what);
}

void OutputFile::Commit() {
  if (committed_) return;
  if (target_.mode == OutputMode::kStdout) {
    std::cout.flush();
    if (!std::cout) Throw("cannot write to standard output", StandardOutputError());
    committed_ = true;
    return;
  }
  stream_->flush();
  if (buffer_->error() != 0) Throw("cannot write", buffer_->error());
  if (!*stream_) Throw("cannot write", 0);
  if (target_.mode == OutputMode::kAtomic && fsync(fd_) != 0) Throw("cannot write (fsync)", errno);
  const int fd = fd_;
  fd_ = -1;
  if (close(fd) != 0) Throw("cannot write (close)", errno);
  if (target_.mode == OutputMode::kAtomic) {
    if (std::rename(temp_path_.c_str(), target_.real_path.c_str()) != 0)
      Throw(fmt::format("cannot rename the temporary {} over it", Quote(temp_path_)), errno);
    UnregisterTemporary(slot_);
    slot_ = -1;
    temp_path_.clear();
  }
  committed_ = true;
}

void CheckInputPath(const std::string& option, const std::string& path) {
  if (path.empty()) Throw(option, path, "empty path (use '-' for standard input)");
  if (path == "-") return;
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) Throw(option, path, std::strerror(errno));
  if (S_ISDIR(st.st_mode)) Throw(option, path, "is a directory");
  if (access(path.c_str(), R_OK) != 0)
    Throw(option, path, fmt::format("not readable: {}", std::strerror(errno)));
}

std::string FlushStandardOutput() {
  std::cout.flush();
  const bool stdio_ok = std::fflush(stdout) == 0 && !std::ferror(stdout);
  if (std::cout && stdio_ok) return "";
  const int error = StandardOutputError();
  return fmt::format("mnemo: cannot write to standard output{}",
                     error != 0 ? std::string(": ") + std::strerror(error) : std::string());
}

}  // namespace mnemo::cli

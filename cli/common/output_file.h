// Where the `mnemo` commands write their results (audit --json/--markdown, oracle --output,
// env rollout --csv), written once for all of them. Nothing already on disk is ever destroyed by a
// failed or interrupted command:
//   "-"                 standard output;
//   a regular file,     written atomically: a temporary file beside the *real* target (symlinks are
//   or a new path       resolved, so a link is written through, never replaced), fsync'd and
//   renamed
//                       over the target when the work is done. The temporary is removed on every
//                       failure and on SIGINT/SIGTERM/SIGHUP/SIGPIPE; the target keeps its mode;
//   a character device  written directly (no temporary, no rename: /dev/null stays a device);
//   or a FIFO           opening a FIFO waits for its reader;
//   anything else       refused before the work starts: a directory, a block device, a socket, a
//                       path whose parent is not a directory, an existing file that is not
//                       writable.
// Every write and the final flush/fsync/close/rename are checked; a failure is a FileError whose
// message names the option, the path and the system's reason.
#pragma once

#include <sys/types.h>

#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>

namespace mnemo::cli {

class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The identity of a file on disk (st_dev, st_ino), to tell whether two paths name one file.
struct FileId {
  dev_t device = 0;
  ino_t inode = 0;
  bool operator==(const FileId&) const = default;
};

// The identity of `path` (symlinks followed), or nullopt if it does not exist.
std::optional<FileId> IdentifyFile(const std::string& path);

enum class OutputMode { kStdout, kDirect, kAtomic };

// A checked output path. Resolving has no side effect; it throws FileError for a path that cannot
// be written ("<option> '<path>': is a directory", ...).
struct OutputTarget {
  std::string option;     // e.g. "--json", for messages
  std::string path;       // as given
  std::string real_path;  // symlinks resolved (the file that is written or replaced)
  OutputMode mode = OutputMode::kAtomic;
  std::optional<FileId> id;  // of the existing target, if any
};

OutputTarget ResolveOutput(const std::string& option, const std::string& path);

// Throws FileError if two targets name the same file (standard output and character devices may be
// named twice).
void RequireDistinct(const OutputTarget& a, const OutputTarget& b);

// An open output. Opening creates the temporary (atomic mode) or opens the device, so that an
// unwritable directory is reported before the work starts. Destroying it without Commit() removes
// the temporary and leaves the target as it was.
class OutputFile {
 public:
  explicit OutputFile(const OutputTarget& target);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ostream& stream();  // std::cout for "-"
  // False once a write has failed (the stream is then in a failed state too).
  bool good() const;
  // Flushes and checks every write; atomic mode: fsync, close and rename over the target. Throws
  // FileError ("<option> '<path>': cannot write: No space left on device").
  void Commit();

  const OutputTarget& target() const { return target_; }

 public:
  class Buffer;  // a checked streambuf over a file descriptor (output_file.cc)

 private:
  [[noreturn]] void Throw(const std::string& what, int error) const;

  OutputTarget target_;
  std::string temp_path_;
  int fd_ = -1;
  int slot_ = -1;  // the temporary's slot in the signal-cleanup table
  std::unique_ptr<Buffer> buffer_;
  std::unique_ptr<std::ostream> stream_;
  bool committed_ = false;
};

// An input path checked before the work: "-" (stdin) or an existing file that is not a directory.
// Throws FileError ("--input '.': is a directory").
void CheckInputPath(const std::string& option, const std::string& path);

// Makes std::cout write to file descriptor 1 through a checked buffer that keeps the errno of a
// failed write (called once, first thing in main).
void UseCheckedStandardOutput();
// Flushes std::cout and checks that everything written to standard output arrived. Returns an
// empty string on success, else the message to print ("mnemo: cannot write to standard output:
// No space left on device").
std::string FlushStandardOutput();

}  // namespace mnemo::cli

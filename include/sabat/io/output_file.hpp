#pragma once
// Output paths that never destroy what they should not.
//
// Every output of every command goes through this module:
//  - before any work, check_outputs() resolves each requested path and
//    refuses (InputError, exit 2) what cannot or must not be written: a
//    missing or unwritable folder (a probe file is created and removed), a
//    folder, a block device, a socket, a symlink loop, an output that is one
//    of the run's inputs (same device and inode, whatever the spelling), two
//    outputs that are the same file;
//  - AtomicOutput writes the file: a regular target (or a new one) is
//    written under "TARGET.partial-PID" and renamed over the target when
//    complete, so that a failed or interrupted write leaves the old file
//    intact and no partial file under the target's name; a symlink is
//    followed and its final target replaced, the link itself is kept; an
//    existing character device or FIFO (/dev/null, a named pipe) is written
//    through, never replaced: the data is assembled in a temporary file of
//    the temporary folder and copied into it when complete.
// The temporary files are registered for removal on SIGINT, SIGTERM and
// SIGHUP (pending_files.hpp).

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace sabat::io {

//! Where an output path really writes.
struct OutputTarget {
  enum class Kind {
    New,           //!< no file there yet: created by rename
    Regular,       //!< a regular file: replaced by rename
    WriteThrough,  //!< a character device or FIFO: written into, never replaced
  };
  std::filesystem::path requested;  //!< as given
  std::filesystem::path path;       //!< symlinks followed
  Kind kind = Kind::New;
};

//! Follows symlinks (a chain; a relative link is relative to its folder) and
//! classifies the final target. InputError naming `option` and the path for
//! a folder, a block device, a socket, a symlink loop, or a missing folder.
OutputTarget resolve_output(const std::filesystem::path& path, const std::string& option);

//! The files a run reads, for check_outputs.
class RunInputs {
 public:
  //! A file the run reads (`what` names it in messages: "the flight file").
  //! Missing files are ignored (the readers report them).
  void add_file(const std::filesystem::path& file, const std::string& what);
  //! Every regular file in `folder` whose name matches the fnmatch `pattern`
  //! (empty: every file), e.g. a sounding folder or glob.
  void add_folder(const std::filesystem::path& folder, const std::string& pattern,
                  const std::string& what);

  struct Entry {
    dev_t dev = 0;
    ino_t ino = 0;
    std::string path;
    std::string what;
  };
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  std::vector<Entry> entries_;
};

//! One requested output: its path (empty: not requested) and the option or
//! key that named it (messages).
struct OutputRequest {
  std::filesystem::path path;
  std::string option;
};

//! The checks of the file comment, before the first flight. Throws
//! InputError "OPTION PATH: reason" on the first problem.
//! Also remembers `inputs` (set_run_inputs) for the final renames.
void check_outputs(const std::vector<OutputRequest>& outputs, const RunInputs& inputs = {});

//! The run's inputs that every AtomicOutput checks its target against when
//! it starts writing and again, atomically with the rename, when it
//! commits: a path replaced during the run by a symlink or a hard link to
//! an input is refused (RunError), the input left as it was.
void set_run_inputs(const RunInputs& inputs);

//! One output file being written (see the file comment). Write the data to
//! temp_path(), then commit(). The destructor removes the temporary file
//! unless commit() succeeded.
class AtomicOutput {
 public:
  //! Resolves the target (resolve_output; InputError) and registers the
  //! temporary name for removal on signals. Creates nothing.
  explicit AtomicOutput(const std::filesystem::path& target);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const OutputTarget& target() const { return target_; }
  //! Moves the complete temporary file into place (rename, or copy into a
  //! write-through target). RunError naming both paths on failure; the
  //! temporary file is then removed and the old target left as it was.
  void commit();

 private:
  void rename_into_place();
  OutputTarget target_;
  std::filesystem::path temp_;
  int slot_ = -1;
  bool committed_ = false;
};

//! The bytes of `text` written as one output file through AtomicOutput.
//! RunError on an I/O failure.
void write_output_text(const std::filesystem::path& path, const std::string& text);

//! Creates and removes a probe file in `folder`. False when that fails;
//! `why` receives the system's reason.
bool folder_is_writable(const std::filesystem::path& folder, std::string* why = nullptr);

}  // namespace sabat::io

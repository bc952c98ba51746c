#pragma once
// Temporary output files that an interrupted process must not leave behind.
//
// Outputs are written under a temporary name ("OUT.partial-PID") and renamed
// into place when complete (output_file.hpp). A process ended by SIGINT,
// SIGTERM or SIGHUP while such a file exists would leave it behind; the
// files registered here are unlinked by a signal handler, which then
// restores the default action and re-raises the signal, so that the process
// still ends by that signal (exit status 128 + signal in a shell).
//
// The registry is a fixed table of path buffers written before a slot is
// published with an atomic flag: the handler only reads published slots and
// calls unlink() and raise(), which are async-signal-safe. The handlers are
// installed on the first registration, and only for signals whose action is
// the default one (a signal the caller ignores, as under nohup, stays
// ignored). SIGKILL cannot be caught: a killed process leaves its partial
// file, under a name that no reader takes for an output.

#include <filesystem>

namespace sabat::io {

//! Registers a file to be unlinked on SIGINT, SIGTERM or SIGHUP until it is
//! released. Returns the slot, or -1 when the path is too long or the table
//! (64 files) is full; the file is then still removed by the normal paths.
int register_pending_file(const std::filesystem::path& path);

//! Registers a folder to be removed (rmdir) on those signals, after every
//! registered file is unlinked: a folder built aside (`sabat forecast`)
//! whose files are all registered disappears with them. Released by
//! release_pending_file. -1 as register_pending_file.
int register_pending_folder(const std::filesystem::path& path);

//! Releases a slot of register_pending_file (no-op for -1).
void release_pending_file(int slot);

//! Test hook of the writers, called once a temporary output has been
//! written and before it is moved into place: when the environment variable
//! SABAT_TEST_SIGNAL_WHILE_WRITING holds a signal number, that signal is
//! raised here, so that tests can interrupt a write at a known point.
void pending_file_test_point();

}  // namespace sabat::io

// Small file helpers shared by the loaders and writers.
//
// Inputs: every file abical reads must be a regular file (a directory, a FIFO,
// a device or a socket is refused with its kind named), and files read whole
// (configs, results, schemes, truths) are capped at kMaxWholeFileBytes.
// Outputs: written to a temporary created with mkstemp beside the target
// (O_EXCL, never following a planted link), then renamed over it; the target
// must be absent or a regular file (a symlink, a device, a FIFO or a folder is
// refused, never replaced). The temporary is removed on every failure path,
// including SIGINT, SIGTERM, SIGHUP, SIGPIPE and SIGXFSZ. Inputs and outputs
// are compared by canonical path whether or not the output exists yet.
#ifndef ABICAL_UTIL_IO_UTIL_H_
#define ABICAL_UTIL_IO_UTIL_H_

#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "abical/status.h"

namespace abical {

// Files read whole (YAML) are refused above this size, with the cap named.
constexpr long long kMaxWholeFileBytes = 64LL << 20;  // 64 MiB

// Refuses (kIoError / kInvalidInput, naming the path) when `path` cannot be
// opened or is not a regular file (after following links): "is a directory",
// "is a FIFO (pipe)", "is a character device", ...
Status CheckRegularInput(const std::string& path);

// A piece of a file for a message: printable ASCII as is, other bytes as
// \xNN, at most 40 characters (then "..."): binary junk never reaches a terminal raw.
std::string Printable(std::string_view s);

// True when `s` is valid shortest-form UTF-8 (no surrogates, <= U+10FFFF).
bool IsValidUtf8(std::string_view s);

// A FILE* for streaming a regular input file ("rb"), or the refusal.
using FilePtr = std::unique_ptr<FILE, int (*)(FILE*)>;
Expected<FilePtr> OpenInputFile(const std::string& path);

// The canonical absolute form of `path` whether or not it exists: its folder
// resolved with realpath, and the last component resolved too when it is an
// existing link. Empty when the folder does not exist.
std::string CanonicalPath(const std::string& path);

// True when two paths name the same file, existing or not (same canonical
// path, or same device and inode).
bool SamePath(const std::string& a, const std::string& b);

std::string JoinLines(const std::vector<std::string>& lines);

// `s` with every byte that is not part of valid UTF-8 (a Latin-1 file name,
// a truncated sequence, an overlong form, a surrogate) as the text \xNN; valid
// UTF-8 as is. The one policy for names in text and JSON output: a result,
// its JSON and Python always read; the same name escapes the same way (so a
// result written twice is the same text).
std::string EscapeNonUtf8(std::string_view s);

// `s` as a YAML double-quoted scalar that reads back to exactly `s`: quotes,
// backslashes and control bytes escaped ("a: b" or "#x" stay text); bytes
// that are not UTF-8 read back as \xNN text (EscapeNonUtf8).
std::string QuoteYamlString(const std::string& s);

}  // namespace abical

#endif  // ABICAL_UTIL_IO_UTIL_H_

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
#ifndef ABICAL_IO_UTIL_H_
#define ABICAL_IO_UTIL_H_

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

Expected<std::string> ReadWholeFile(const std::string& path);

// A piece of a file for a message: printable ASCII as is, other bytes as
// \xNN, at most 40 characters (then "..."): binary junk never reaches a terminal raw.
std::string Printable(std::string_view s);

// Stored or foreign text for a terminal, a tab-separated line or a message,
// whole: valid UTF-8 printable characters as they are; C0 controls (tab and
// newline too), DEL, C1 controls, the bidirectional overrides and isolates
// (U+202A..U+202E, U+2066..U+2069), U+2028/U+2029 and every byte that is not
// part of valid shortest-form UTF-8 as \xNN per byte. A string that needs no
// escape comes back unchanged, so escaping twice changes nothing more.
std::string EscapeText(std::string_view s);
// True when `s` is valid shortest-form UTF-8 (no surrogates, <= U+10FFFF).
bool IsValidUtf8(std::string_view s);

// A FILE* for streaming a regular input file ("rb"), or the refusal.
using FilePtr = std::unique_ptr<FILE, int (*)(FILE*)>;
Expected<FilePtr> OpenInputFile(const std::string& path);

// The inputs' digests for provenance (issue 26 class 10). While a scope is
// alive, every file read through OpenInputFile or ReadWholeFile is hashed
// (SHA-256) over exactly the bytes the reader is given, in the same read, and
// recorded when the read reaches the end of the file (a sniff of the first
// lines records nothing). The recorded digest is then that of the data the
// numbers came from, whatever happens to the file afterwards; two whole reads
// of one file that disagree (it was written meanwhile) are refused by Find.
// Outside a scope nothing is hashed. One scope at a time (the innermost wins).
class InputDigestScope {
 public:
  InputDigestScope();
  ~InputDigestScope();
  InputDigestScope(const InputDigestScope&) = delete;
  InputDigestScope& operator=(const InputDigestScope&) = delete;
  struct Digest {
    long long size = 0;
    std::string sha256;
  };
  // The digest of `path` (compared by canonical path) as read in this scope:
  // kInternal when it was not read whole, kInvalidInput when two reads differed.
  Expected<Digest> Find(const std::string& path) const;
  // The live scope, or nullptr.
  static InputDigestScope* Current();
  // Called by the readers (the canonical path).
  void Record(const std::string& canonical, long long size, const std::string& sha256);

 private:
  struct Entry {
    Digest digest;
    std::string other;  // a second read's differing digest
  };
  std::vector<std::pair<std::string, Entry>> files_;
  InputDigestScope* outer_;
};

// Writes `contents` to `path` atomically: a temporary file beside it, then
// rename. Refuses to write over any of `inputs` (compared as canonical paths)
// and over anything that is not a regular file.
Status WriteFileAtomic(const std::string& path, const std::string& contents,
                       const std::vector<std::string>& inputs = {});
// The same for output produced piece by piece (too large to hold in memory):
// `produce` is given a sink that appends to the temporary file.
Status WriteFileAtomicStreamed(
    const std::string& path,
    const std::function<void(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs = {});

// The same for a producer that can fail part way (a bad input row): on an
// error status the temporary file is removed, nothing appears at `path`, and
// the status is returned.
Status WriteFileAtomicChecked(
    const std::string& path,
    const std::function<Status(const std::function<void(std::string_view)>&)>& produce,
    const std::vector<std::string>& inputs = {});

// The canonical absolute form of `path` whether or not it exists: its folder
// resolved with realpath, and the last component resolved too when it is an
// existing link. Empty when the folder does not exist.
std::string CanonicalPath(const std::string& path);

// True when two paths name the same file, existing or not (same canonical
// path, or same device and inode).
bool SamePath(const std::string& a, const std::string& b);

// Checks a command's outputs before any work: each output (empty ones are
// skipped) must differ from every input and from every other output (by
// canonical path, existing or not) and be writable as a regular file
// (absent or a regular file; its folder exists). `flags` names each output's
// flag for the message ("-o", "--report"); same length as `outputs`.
Status CheckOutputs(const std::vector<std::string>& outputs, const std::vector<std::string>& flags,
                    const std::vector<std::string>& inputs);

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

// Shortest round-trip text of a double ("%.17g", trimmed).
std::string FormatDouble(double v);

}  // namespace abical

#endif  // ABICAL_IO_UTIL_H_

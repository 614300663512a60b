// Helpers shared by the tests: temporary folders, files, running the CLI.
#ifndef ABICAL_TESTS_TEST_SUPPORT_H_
#define ABICAL_TESTS_TEST_SUPPORT_H_

#include <string>
#include <vector>

#include "abical/model.h"

namespace abical::test {

// A fresh empty folder, removed when the object goes.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

void WriteText(const std::string& path, const std::string& text);
std::string ReadText(const std::string& path);
bool FileExists(const std::string& path);
// Names of the files in a folder.
std::vector<std::string> ListDir(const std::string& path);

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};
// Runs the abical binary with `args` (a shell-quoted string).
CliRun RunCli(const std::string& args);

// A plausible quartz-flex ABI: scales near 1.25 mA/g (in output units),
// biases of a few mg, misalignments of tens of arcseconds.
Calibration QuartzFlexTruth();

std::string SourceDir();
std::string SharedDir();

}  // namespace abical::test

#endif  // ABICAL_TESTS_TEST_SUPPORT_H_

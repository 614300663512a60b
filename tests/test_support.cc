#include "test_support.h"

#include <dirent.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace abical::test {

TempDir::TempDir() {
  char tmpl[] = "/tmp/abical-test-XXXXXX";
  const char* p = mkdtemp(tmpl);
  if (p == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = p;
}

TempDir::~TempDir() {
  const std::string cmd = "rm -rf '" + path_ + "'";
  if (std::system(cmd.c_str()) != 0) {
    // Nothing to do: a leftover temp folder is harmless.
  }
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream o(path, std::ios::binary);
  o << text;
}

std::string ReadText(const std::string& path) {
  std::ifstream i(path, std::ios::binary);
  std::ostringstream s;
  s << i.rdbuf();
  return s.str();
}

bool FileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

std::vector<std::string> ListDir(const std::string& path) {
  std::vector<std::string> names;
  if (DIR* d = opendir(path.c_str())) {
    while (dirent* e = readdir(d)) {
      std::string n = e->d_name;
      if (n != "." && n != "..") names.push_back(n);
    }
    closedir(d);
  }
  return names;
}

CliRun RunCli(const std::string& args) {
  TempDir t;
  const std::string out = t.File("out"), err = t.File("err");
  const std::string cmd =
      std::string("'") + ABICAL_CLI + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

Calibration QuartzFlexTruth() {
  Calibration c;
  const double as = kArcsecToRad;
  c.bias = {2.1e-3, -1.4e-3, 0.8e-3};
  c.scale = {1.2504, 1.2487, 1.2519};
  c.mis = {25 * as, -40 * as, 18 * as, 33 * as, -27 * as, 12 * as};
  return c;
}

std::string SourceDir() { return ABICAL_SOURCE_DIR; }
std::string SharedDir() { return ABICAL_SHARED_DIR; }

}  // namespace abical::test

#include "util/yaml_util.h"

#include <cmath>
#include <sstream>
#include <unordered_map>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

namespace abical::yaml {

namespace {

// Thrown by the checker to stop the parse at the first problem.
struct Refusal {
  std::string message;
};

// Walks the parser's events before any node is built and refuses what
// yaml-cpp would accept silently or expand without bound: a key twice in one
// map (readers would disagree on which wins), aliases (a small file of
// nested aliases expands to gigabytes), nesting deeper than kMaxDepth, and
// (checked by the caller) a second document.
class Checker : public YAML::EventHandler {
 public:
  explicit Checker(const std::string& source) : source_(source) {}

  void OnDocumentStart(const YAML::Mark& mark) override { doc_line_ = mark.line; }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { Node(mark, true, "null"); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override {
    throw Refusal{At(mark) +
                  ": YAML aliases (*name) are not accepted in abical files; write "
                  "the value out"};
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    Node(mark, true, value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    Node(mark, false, "");
    Push(mark, false);
  }
  void OnSequenceEnd() override { stack_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    Node(mark, false, "");
    Push(mark, true);
  }
  void OnMapEnd() override { stack_.pop_back(); }

  int doc_line() const { return doc_line_; }

 private:
  static constexpr size_t kMaxDepth = 64;
  struct Frame {
    bool is_map = false;
    bool expect_key = true;
    std::unordered_map<std::string, int> keys;  // key -> 0-based line
  };

  std::string At(const YAML::Mark& mark) const {
    return source_ + ":" + std::to_string(mark.line + 1);
  }
  void Push(const YAML::Mark& mark, bool is_map) {
    if (stack_.size() >= kMaxDepth) {
      throw Refusal{At(mark) + ": YAML nested deeper than " + std::to_string(kMaxDepth) +
                    " levels"};
    }
    stack_.push_back(Frame{is_map, true, {}});
  }
  void Node(const YAML::Mark& mark, bool scalar, const std::string& value) {
    if (stack_.empty() || !stack_.back().is_map) return;
    Frame& f = stack_.back();
    const bool is_key = f.expect_key;
    f.expect_key = !f.expect_key;
    if (!is_key || !scalar) return;
    auto [it, inserted] = f.keys.emplace(value, mark.line);
    if (!inserted) {
      throw Refusal{At(mark) + ": duplicate key '" + value + "' (first at line " +
                    std::to_string(it->second + 1) + ")"};
    }
  }

  const std::string& source_;
  std::vector<Frame> stack_;
  int doc_line_ = 0;
};

}  // namespace

Expected<YAML::Node> Load(const std::string& text, const std::string& source) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    Checker first(source);
    if (parser.HandleNextDocument(first)) {
      Checker second(source);
      if (parser.HandleNextDocument(second)) {
        return InvalidInput(source + ":" + std::to_string(second.doc_line() + 1) +
                            ": a second YAML document ('---'); an abical file holds one");
      }
    }
    return YAML::Load(text);
  } catch (const Refusal& r) {
    return InvalidInput(r.message);
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                        std::to_string(e.mark.column + 1) + ": not valid YAML: " + e.msg);
  }
}

std::string Where(const std::string& source, const YAML::Node& n) {
  return source + ":" + std::to_string(n.Mark().line + 1);
}

void ForEachNumber(const YAML::Node& map, const std::string& source, const std::string& skip,
                   const std::function<void(const std::string&, double, const std::string&)>& fn,
                   std::vector<std::string>* errors) {
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (key == skip) continue;
    const std::string where = Where(source, kv.first);
    double v = 0.0;
    try {
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      errors->push_back(where + ": '" + key + "' must be a number");
      continue;
    }
    if (!std::isfinite(v)) {
      errors->push_back(where + ": '" + key + "' must be finite");
      continue;
    }
    fn(key, v, where);
  }
}

Status ReadMatrix(const YAML::Node& n, int rows, int cols, const std::string& what,
                  Eigen::MatrixXd* m) {
  if (!n || !n.IsSequence() || static_cast<int>(n.size()) != rows) {
    return InvalidInput(what + ": expected a list of " + std::to_string(rows) + " rows");
  }
  m->resize(rows, cols);
  for (int i = 0; i < rows; ++i) {
    if (!n[i].IsSequence() || static_cast<int>(n[i].size()) != cols) {
      return InvalidInput(what + ": row " + std::to_string(i + 1) + " must have " +
                          std::to_string(cols) + " numbers");
    }
    for (int j = 0; j < cols; ++j) (*m)(i, j) = n[i][j].as<double>();
  }
  return Status::Ok();
}

}  // namespace abical::yaml

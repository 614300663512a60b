#include "abical/result.h"

#include <charconv>
#include <cmath>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {
namespace {

// ordered_json: objects keep the key order of the YAML file.
using Json = nlohmann::ordered_json;

// A plain scalar: a number when all of it reads as one (from_chars: the
// double FormatDouble wrote, exactly), a boolean, null, else the string.
Json PlainScalar(const std::string& s) {
  if (s == "~" || s == "null" || s == "Null" || s == "NULL" || s.empty()) return nullptr;
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  if (s == ".inf" || s == "-.inf" || s == "+.inf" || s == ".nan" || s == ".NaN") return nullptr;
  const char* b = s.data() + (s[0] == '+' ? 1 : 0);
  const char* e = s.data() + s.size();
  long long i = 0;
  if (auto r = std::from_chars(b, e, i); r.ec == std::errc() && r.ptr == e) return i;
  unsigned long long u = 0;  // a seed up to 2^64 - 1
  if (auto r = std::from_chars(b, e, u); r.ec == std::errc() && r.ptr == e) return u;
  double d = 0.0;
  if (auto r = std::from_chars(b, e, d); r.ec == std::errc() && r.ptr == e && std::isfinite(d)) {
    return d;
  }
  return s;
}

Json ToJson(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      Json o = Json::object();
      for (const auto& kv : n) o[EscapeNonUtf8(kv.first.Scalar())] = ToJson(kv.second);
      return o;
    }
    case YAML::NodeType::Sequence: {
      Json a = Json::array();
      for (const auto& v : n) a.push_back(ToJson(v));
      return a;
    }
    case YAML::NodeType::Scalar:
      // yaml-cpp tags a quoted scalar "!" and a plain one "?".
      // Bytes that are not UTF-8 (a hand-edited file) as \xNN text, the
      // policy of every writer (EscapeNonUtf8): JSON output is always possible.
      return n.Tag() == "!" ? Json(EscapeNonUtf8(n.Scalar()))
                            : PlainScalar(EscapeNonUtf8(n.Scalar()));
    default:
      return nullptr;
  }
}

}  // namespace

Expected<std::string> YamlToJson(const std::string& yaml_text, const std::string& source) {
  Expected<YAML::Node> doc = yaml::Load(yaml_text, source);
  if (!doc.ok()) return doc.status();
  try {
    return ToJson(*doc).dump(2) + "\n";
  } catch (const std::exception& e) {  // YAML::Exception, json's type_error on bad UTF-8
    return InvalidInput(source + ": cannot write as JSON: " + e.what());
  }
}

}  // namespace abical

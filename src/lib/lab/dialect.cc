// The simulator's dialect file (docs/lab.md): its rules, and the built-in
// one that configs/lab_sim.yaml speaks.
#include <yaml-cpp/yaml.h>

#include <set>

#include "lab/instruments.h"
#include "util/io_util.h"
#include "util/yaml_util.h"

namespace abical {

std::string DefaultInstrumentsDialect() {
  return R"(abical_instruments: 1
table:
  eol: "\r\n"
  rules:
    - {match: '^REMOTE ON$', reply: 'OK'}
    - {match: '^MOVE:TILT (?P<tilt>[-+0-9.eE]+)$', reply: 'OK'}
    - {match: '^MOVE:ROT (?P<rotary>[-+0-9.eE]+)$', reply: 'OK'}
    - {match: '^POS\?$', reply: '{tilt:.6f},{rotary:.6f}'}
    - {match: '^STATE\?$', reply: '{state}'}
    - {match: '^ABORT$', reply: 'OK', stop: true}
  moving: MOVING
  idle: IDLE
  unknown: 'ERROR,unknown command'
  error: 'ERROR,{message}'
stream:
  eol: "\n"
  line: '{n},{vx:.9e},{vy:.9e},{vz:.9e},{temp_c:.3f}'
)";
}

namespace lab {
namespace {

Status Keys(const YAML::Node& n, const std::string& source, const std::string& section,
            const std::set<std::string>& keys) {
  if (!n.IsMap()) return InvalidInput(yaml::Where(source, n) + ": '" + section + "' must be a map");
  for (const auto& kv : n) {
    if (!keys.count(kv.first.Scalar()))
      return InvalidInput(yaml::Where(source, kv.first) + ": unknown key '" + section + "." +
                          kv.first.Scalar() + "'");
  }
  return Status::Ok();
}

Status Str(const YAML::Node& n, const std::string& key, const std::string& source,
           std::string* out) {
  if (!n[key]) return Status::Ok();
  if (!n[key].IsScalar())
    return InvalidInput(yaml::Where(source, n[key]) + ": '" + key + "' must be a string");
  *out = n[key].Scalar();
  return Status::Ok();
}

Status ParseRule(const YAML::Node& r, const std::string& source, DialectRule* rule) {
  if (Status s = Keys(r, source, "table.rules[]", {"match", "reply", "stop"}); !s.ok()) return s;
  std::string match;
  if (Status s = Str(r, "match", source, &match); !s.ok()) return s;
  auto p = Pattern::Compile(match);
  if (!p.ok()) return InvalidInput(yaml::Where(source, r) + ": " + p.status().message());
  rule->match = *p;
  for (const std::string& g : p->GroupNames()) rule->move |= g == "tilt" || g == "rotary";
  rule->has_reply = r["reply"] && !r["reply"].IsNull();
  if (Status s = Str(r, "reply", source, &rule->reply); !s.ok()) return s;
  if (Status s = CheckTemplate(rule->reply, {"tilt", "rotary", "state"}); !s.ok())
    return InvalidInput(yaml::Where(source, r) + ": " + s.message());
  if (r["stop"]) rule->stop = r["stop"].as<bool>();
  return Status::Ok();
}

}  // namespace

Expected<Dialect> ParseDialectYaml(const std::string& text, const std::string& source) {
  auto doc = yaml::Load(text, source);
  if (!doc.ok()) return doc.status();
  const YAML::Node& root = *doc;
  if (Status s = Keys(root, source, "dialect", {"abical_instruments", "table", "stream"}); !s.ok())
    return s;
  Dialect d;
  try {
    if (const YAML::Node t = root["table"]) {
      if (Status s =
              Keys(t, source, "table", {"eol", "rules", "moving", "idle", "unknown", "error"});
          !s.ok())
        return s;
      for (auto [k, f] : {std::pair{"eol", &d.table_eol}, std::pair{"moving", &d.moving},
                          std::pair{"idle", &d.idle}, std::pair{"unknown", &d.unknown},
                          std::pair{"error", &d.error}}) {
        if (Status s = Str(t, k, source, f); !s.ok()) return s;
      }
      if (Status s = CheckTemplate(d.error, {"message"}); !s.ok())
        return InvalidInput(source + ": table.error: " + s.message());
      if (t["rules"]) {
        if (!t["rules"].IsSequence())
          return InvalidInput(yaml::Where(source, t["rules"]) + ": 'table.rules' must be a list");
        for (const auto& r : t["rules"]) {
          DialectRule rule;
          if (Status s = ParseRule(r, source, &rule); !s.ok()) return s;
          d.rules.push_back(rule);
        }
      }
    }
    if (const YAML::Node s = root["stream"]) {
      if (Status k = Keys(s, source, "stream", {"eol", "line", "header"}); !k.ok()) return k;
      for (auto [k, f] : {std::pair{"eol", &d.stream_eol}, std::pair{"line", &d.stream_line},
                          std::pair{"header", &d.stream_header}}) {
        if (Status st = Str(s, k, source, f); !st.ok()) return st;
      }
      if (Status t = CheckTemplate(d.stream_line, {"n", "time_s", "vx", "vy", "vz", "temp_c"});
          !t.ok())
        return InvalidInput(source + ": stream.line: " + t.message());
    }
  } catch (const YAML::Exception& e) {
    return InvalidInput(source + ": " + e.what());
  }
  if (d.table_eol.empty() || d.stream_eol.empty())
    return InvalidInput(source + ": an eol must not be empty");
  return d;
}

}  // namespace lab
}  // namespace abical

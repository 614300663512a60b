// The simulated instruments of `abical instruments`: a table that speaks a
// dialect (rules: a PCRE2 pattern per command, a reply template) with a
// finite slew rate and a ringing platform, and a triad streaming through the
// model (model.h) at the table's actual angles, motion included, with the
// noise of a noise model (allan.h's SimulateNoise).
#ifndef ABICAL_LAB_INSTRUMENTS_H_
#define ABICAL_LAB_INSTRUMENTS_H_

#include <string>
#include <vector>

#include "abical/calibrate.h"
#include "lab/line_protocol.h"

namespace abical::lab {

struct DialectRule {
  Pattern match;      // the command; groups tilt and/or rotary set the targets
  std::string reply;  // template: {tilt} {rotary} (the encoder's), {state}
  bool has_reply = true;
  bool stop = false;  // stops the table where it is
  bool move = false;  // has a tilt or rotary group
};

struct Dialect {
  std::string table_eol = "\r\n";
  std::vector<DialectRule> rules;
  std::string moving = "MOVING", idle = "IDLE";   // {state}
  std::string unknown = "ERROR,unknown command";  // the reply to a command no rule matches
  std::string error = "ERROR,{message}";          // the error fault's reply
  std::string stream_eol = "\n";
  // {n} {time_s} {vx} {vy} {vz} {temp_c}
  std::string stream_line = "{n},{vx:.9e},{vy:.9e},{vz:.9e},{temp_c:.3f}";
  std::string stream_header;  // sent first to every stream client ("": none)
};

Expected<Dialect> ParseDialectYaml(const std::string& text, const std::string& source);

}  // namespace abical::lab

#endif  // ABICAL_LAB_INSTRUMENTS_H_

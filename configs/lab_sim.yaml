# abical config: the eight-position run on the simulated instruments
# (`abical instruments`, docs/lab.md), whose dialect this table: and stream:
# speak. scripts/demo:
#   abical instruments --truth datasets/abi_truth.yaml --slew 3000 &   # prints its two endpoints
#   abical run configs/lab_sim.yaml -o build/lab.csv --result build/lab.yaml \
#       --table tcp://127.0.0.1:PORT --stream tcp://127.0.0.1:PORT
# A real table's config has the same keys with its own commands (docs/formats.md).
abical_config: 1
plan:
  scheme: eight               # the positions, in the order the table visits them
  tilt_deg: 35.264389682754654
sensor:
  output_unit: mA
  nominal_scale: 1.25         # also the direction check's scale (its sign matters)

table:
  connect: tcp://127.0.0.1:5025   # or serial:///dev/ttyUSB0?baud=115200&parity=none&stop=1
  eol: "\r\n"                 # written after every command; replies end with it ("\n" also accepted)
  timeout_s: 5                # for each reply
  init: ["REMOTE ON"]         # sent once after connecting
  move: ["MOVE:TILT {tilt:.6f}", "MOVE:ROT {rotary:.6f}"]  # degrees; format specs as in Python
  ack: "^OK$"                 # every command's reply must match
  error: "^ERROR,(?P<message>.*)"  # stops the run with the table's message
  position: {query: "POS?", reply: "^(?P<tilt>[-+0-9.eE]+),(?P<rotary>[-+0-9.eE]+)$"}
  in_position: {query: "STATE?", reply: "^IDLE", poll_s: 0.05, timeout_s: 60}
  stop: "ABORT"               # on SIGINT, SIGTERM, any error, and before exit
  limits: {tilt_deg: [-400, 400], rotary_deg: [-400, 400]}

stream:
  connect: tcp://127.0.0.1:5026   # or udp://HOST:PORT, serial://..., or exec: [prog, args]
  fields: ["-", vx, vy, vz, temp_c]  # the simulator's line: sample counter, vx, vy, vz, temp_c
  separator: ","
  rate_hz: 200
  skip_invalid: 10            # unparsable lines skipped per hold, then an error
  timeout_s: 2                # no line for this long: the stream stopped

run:
  settle_s: 0.1               # after in position, then until the still check passes
  settle_timeout_s: 30
  still_window_s: 0.1
  dwell_s: 0.5                # seconds recorded per position (a real unit: design --noise's advice)
  direction_tolerance_deg: 5

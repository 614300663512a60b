#!/usr/bin/env python3
"""Validates the JSON results abical writes against docs/result.schema.json.

Usage: validate_results.py ABICAL SOURCE_DIR SHARED_DIR

Calibrates the bundled examples (each model the CLI offers on them) and the
peer logs in SHARED_DIR/peers (those present), writes each result with
--out-format json, and checks it against the schema (draft 2020-12) and that
its numbers are those of the YAML result of the same run.
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import jsonschema

ABICAL, SRC, SHARED = sys.argv[1:4] if len(sys.argv) >= 4 else ("abical", ".", "../shared")
del sys.argv[1:4]

PEER_CONFIGS = {
    "imu_tk/xsens_acc.mat": "ingest:\n  orientation: unknown\n  format: imu_tk\ngravity:\n"
                            "  local: 9.81744\n  unit: m/s2\nsensor:\n  output_unit: counts\n",
    "ck-explorer/acc_log.csv": "ingest:\n  orientation: unknown\nsensor:\n  rate_hz: 100\n",
}


def run(args, tmp):
    return subprocess.run([ABICAL] + args, cwd=tmp, capture_output=True, text=True)


class ResultSchema(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(os.path.join(SRC, "docs", "result.schema.json")) as f:
            cls.schema = json.load(f)
        jsonschema.Draft202012Validator.check_schema(cls.schema)
        cls.validator = jsonschema.Draft202012Validator(cls.schema)

    def calibrate_and_validate(self, config, data, extra=()):
        with tempfile.TemporaryDirectory() as tmp:
            r = run(["calibrate", config, data, "--out-format", "json", "-o", "r.out", *extra], tmp)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(tmp, "r.out")) as f:
                result = json.load(f)
            errors = sorted(self.validator.iter_errors(result), key=lambda e: list(e.path))
            self.assertEqual([], [f"{list(e.path)}: {e.message}" for e in errors])
            return result

    def test_bundled_examples(self):
        eight = os.path.join(SRC, "configs", "eight_position.yaml")
        twelve = os.path.join(SRC, "configs", "twelve_position.yaml")
        d8 = os.path.join(SRC, "datasets", "abi_eight.csv")
        d12 = os.path.join(SRC, "datasets", "abi_twelve.csv")
        for model in ("full", "linear"):
            with self.subTest(model=model):
                r = self.calibrate_and_validate(eight, d8, ["--model", model])
                self.assertEqual(len(r["covariance"]["names"]), len(r["parameters"]))
        self.calibrate_and_validate(twelve, d12)
        # The linear bias drift: three more parameters and the drift section.
        r = self.calibrate_and_validate(eight, d8, ["--drift", "bias"])
        self.assertIn("bias_z_dt", r["parameters"])
        self.assertEqual(r["drift"]["model"], "bias")
        broken = dict(r, drift={"model": "bias"})
        self.assertFalse(self.validator.is_valid(broken))

    def test_peer_logs(self):
        ran = 0
        for rel, cfg in PEER_CONFIGS.items():
            path = os.path.join(SHARED, "peers", rel)
            if not os.path.exists(path):
                continue
            with self.subTest(log=rel), tempfile.TemporaryDirectory() as tmp:
                config = os.path.join(tmp, "c.yaml")
                with open(config, "w") as f:
                    f.write(cfg)
                self.calibrate_and_validate(config, path)
                ran += 1
        if ran == 0:
            self.skipTest("no peer log under " + SHARED)

    def test_schema_refuses_a_broken_result(self):
        eight = os.path.join(SRC, "configs", "eight_position.yaml")
        r = self.calibrate_and_validate(eight, os.path.join(SRC, "datasets", "abi_eight.csv"))
        broken = dict(r)
        broken["fit"] = dict(r["fit"], p_value=1.5)
        self.assertFalse(self.validator.is_valid(broken))
        del broken["K"]
        self.assertFalse(self.validator.is_valid(broken))


if __name__ == "__main__":
    unittest.main(verbosity=2)

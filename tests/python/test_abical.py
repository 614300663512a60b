"""The Python module against the CLI: the same numbers to the last digit.

Run by ctest (python_module) with PYTHONPATH=build/python and ABICAL_CLI,
ABICAL_SOURCE_DIR, ABICAL_SHARED_DIR set.
"""
import json
import os
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

import abical

CLI = os.environ.get("ABICAL_CLI", "abical")
SRC = os.environ.get("ABICAL_SOURCE_DIR", ".")
SHARED = os.environ.get("ABICAL_SHARED_DIR", "../shared")
EIGHT = os.path.join(SRC, "configs", "eight_position.yaml")
D8 = os.path.join(SRC, "datasets", "abi_eight.csv")
TRUTH = os.path.join(SRC, "datasets", "abi_truth.yaml")


def cli(*args, cwd=None):
    r = subprocess.run([CLI, *args], capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        raise AssertionError(f"abical {' '.join(args)}: {r.returncode}\n{r.stderr}")
    return r


def cli_result(config, data, tmp, name="r.yaml"):
    cli("calibrate", config, data, "-o", os.path.join(tmp, name))
    with open(os.path.join(tmp, name)) as f:
        return f.read()


def without_provenance(yaml_text):
    """The result file without its provenance section, which only the CLI
    records (the command line, the input files and their SHA-256): the rest
    is the library's result, byte for byte."""
    out, skipping = [], False
    for line in yaml_text.splitlines(keepends=True):
        if line.startswith("provenance:"):
            skipping = True
            continue
        if skipping and (line.startswith(" ") or line.startswith("#")):
            continue
        skipping = False
        out.append(line)
    return "".join(out)


class Calibrate(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def assert_same_as_cli(self, r, cli_yaml):
        # The result file text, byte for byte, and so every number to the last
        # digit; the CLI's file also says where it came from.
        self.assertIn("\nprovenance:", cli_yaml)
        self.assertEqual(r.to_yaml(), without_provenance(cli_yaml))
        with open(os.path.join(self.dir, "cli.json"), "w") as f:
            f.write(abical._abical.yaml_to_json(cli_yaml, "cli"))
        with open(os.path.join(self.dir, "cli.json")) as f:
            d = json.load(f)
        np.testing.assert_array_equal(r.K, np.array(d["K"]))
        np.testing.assert_array_equal(r.K_inv, np.array(d["K_inv"]))
        np.testing.assert_array_equal(r.bias, np.array(d["bias"]))
        np.testing.assert_array_equal(r.covariance, np.array(d["covariance"]["estimated"]))
        for k, v in d["parameters"].items():
            self.assertEqual(r.parameters[k], (v["value"], v["sigma"]), k)

    def test_bundled_example_equals_the_cli_result_file(self):
        r = abical.calibrate(EIGHT, D8)
        self.assert_same_as_cli(r, cli_result(EIGHT, D8, self.dir))
        self.assertEqual(r.K.shape, (3, 3))
        self.assertEqual(r.covariance.shape, (12, 12))
        self.assertEqual(r.to_dict()["abical_result"], 1)
        self.assertEqual(json.loads(r.to_json()), r.to_dict())

    def test_simulated_arrays_recover_the_truth_and_equal_the_cli(self):
        truth = {"bias_x": 4.1e-3, "bias_y": -3.7e-3, "bias_z": 3.2e-3, "scale_x": 1.2504,
                 "scale_y": 1.2487, "scale_z": 1.2519, "mis_xy": 1.2e-4, "mis_zx": -1.3e-4}
        csv = os.path.join(self.dir, "sim.csv")
        cols = abical.simulate(truth, EIGHT, seed=7, samples=200, path=csv)
        self.assertEqual(sorted(cols), sorted(["position", "tilt_deg", "rotary_deg", "time_s",
                                               "vx", "vy", "vz"]))
        config = {"sensor": {"output_unit": "mA", "nominal_scale": 1.25}}
        cfg_path = os.path.join(self.dir, "c.yaml")
        with open(cfg_path, "w") as f:
            f.write("sensor:\n  output_unit: mA\n  nominal_scale: 1.25\n")
        r = abical.calibrate(config, cols)
        # Against the CLI on the CSV simulate wrote: the same numbers (the
        # result text differs only in the data's file name, if at all).
        c = abical.read_result(self._write(cli_result(cfg_path, csv, self.dir)))
        np.testing.assert_array_equal(r.K, c.K)
        np.testing.assert_array_equal(r.bias, c.bias)
        np.testing.assert_array_equal(r.covariance, c.covariance)
        # Against the truth, within 4 reported sigma.
        for name, (value, sigma) in r.parameters.items():
            want = truth.get(name, 0.0 if not name.startswith("scale") else 1.0)
            self.assertLess(abs(value - want), 4 * sigma, name)

    def _write(self, text):
        path = os.path.join(self.dir, "cli_result.yaml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_dataframe_input(self):
        try:
            import pandas as pd
        except ImportError:
            self.skipTest("pandas is absent")
        r = abical.calibrate(EIGHT, pd.read_csv(D8, dtype={"position": str}))
        c = abical.calibrate(EIGHT, D8)
        np.testing.assert_array_equal(r.K, c.K)

    def test_peer_log_equals_the_cli_result_file(self):
        log = os.path.join(SHARED, "peers", "ck-explorer", "acc_log.csv")
        if not os.path.exists(log):
            self.skipTest(log + " is absent")
        cfg = os.path.join(self.dir, "ck.yaml")
        with open(cfg, "w") as f:
            f.write("ingest:\n  orientation: unknown\nsensor:\n  rate_hz: 100\n")
        r = abical.calibrate(cfg, log)
        self.assertEqual(r.model, "gravity_norm")
        self.assert_same_as_cli(r, cli_result(cfg, log, self.dir))

    def test_read_result_apply_compare_design(self):
        path = os.path.join(self.dir, "r.yaml")
        cli("calibrate", EIGHT, D8, "-o", path)
        r = abical.read_result(path)
        np.testing.assert_array_equal(r.K, abical.calibrate(EIGHT, D8).K)
        # A reading of K f + bias is f again (the linear model: exact); f = (0, 0, -1) g
        # is the tool pointing straight down: inclination 0 (include/abical/apply.h).
        f = np.array([0.0, 0.0, -1.0])
        out = abical.apply(r, (r.K @ f + r.bias)[None, :])
        np.testing.assert_allclose(out["f_g"][0], f, atol=1e-12)
        self.assertAlmostEqual(out["inclination_deg"][0], 0.0, places=6)
        self.assertGreater(out["f_sigma_g"][0][0], 0.0)
        d = abical.compare(r, path)
        self.assertEqual(d["abical_compare"], 1)
        self.assertEqual(d["joint"]["chi2"], 0)
        des = abical.design(EIGHT)
        self.assertIn("design", des)
        self.assertEqual(len(des["positions"]), 8)


class Noise(unittest.TestCase):
    def test_noise_equals_the_cli_file(self):
        """abical.noise gives the terms and the Allan table of `abical noise -o`."""
        t = np.arange(4000) * 0.01
        rng = np.random.default_rng(3)
        y = 1e-3 * rng.standard_normal((4000, 3))
        with tempfile.TemporaryDirectory() as tmp:
            log = os.path.join(tmp, "static.csv")
            with open(log, "w") as f:
                f.write("time_s,vx,vy,vz\n")
                for k in range(4000):
                    f.write(f"{t[k]:.2f},{y[k, 0]:.9f},{y[k, 1]:.9f},{1 + y[k, 2]:.9f}\n")
            out = os.path.join(tmp, "n.json")
            cli("noise", log, "-o", out, "--out-format", "json")
            with open(out) as f:
                want = json.load(f)
            got = abical.noise(log)
            self.assertEqual(got["noise"], want["noise"])
            self.assertEqual(got["samples"], 4000)
            for axis in "xyz":
                a = got["allan"][axis]
                self.assertIsInstance(a["adev"], np.ndarray)
                self.assertEqual(list(a["m"]), [r["m"] for r in want["allan"][axis]])
                self.assertEqual(list(a["adev"]), [r["adev"] for r in want["allan"][axis]])
            # White noise of 1e-3 per sample at 100 Hz: N = 1e-4 / sqrt(Hz) within 4 sigma.
            w = got["noise"]["x"]["white"]
            self.assertLess(abs(w["value"] - 1e-4), 4 * w["sigma"])
            with self.assertRaises(abical.Error):
                abical.noise(os.path.join(tmp, "absent.csv"))


class Errors(unittest.TestCase):
    def test_bad_config_raises_with_the_file_and_line(self):
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "bad.yaml")
            with open(cfg, "w") as f:
                f.write("model:\n  type: full\n  wobble: 3\n")
            with self.assertRaises(abical.Error) as e:
                abical.calibrate(cfg, D8)
            self.assertIn(cfg + ":3", str(e.exception))
            self.assertIn("wobble", str(e.exception))

    def test_bad_data_and_bad_types_raise(self):
        with self.assertRaises(abical.Error) as e:
            abical.calibrate(EIGHT, "/nonexistent/data.csv")
        self.assertIn("/nonexistent/data.csv", str(e.exception))
        with self.assertRaises(abical.Error):
            abical.calibrate(EIGHT, {"vx": np.zeros(3), "vy": np.zeros(2)})
        with self.assertRaises(TypeError):
            abical.calibrate(42, D8)
        with self.assertRaises(abical.Error) as e:
            abical.calibrate({"robust": {"loss": "foo"}}, D8)
        self.assertIn("foo", str(e.exception))
        self.assertTrue(issubclass(abical.Error, ValueError))


class Hostile(unittest.TestCase):
    """Issue 26, classes 6, 17 and 21: the CLI's checks, names not UTF-8, edited K."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def test_number_checks_as_the_cli(self):
        r = abical.calibrate(EIGHT, D8)
        for z in (float("nan"), float("inf"), -1.0, 0.0):
            with self.assertRaises(abical.Error) as e:
                abical.compare(r, r, z_threshold=z)
            self.assertIn("--z", str(e.exception))
        for sigma in (float("nan"), float("inf"), -1.0):
            with self.assertRaises(abical.Error) as e:
                abical.simulate(TRUTH, EIGHT, samples=5, sigma=sigma)
            self.assertIn("--sigma", str(e.exception))
        with self.assertRaises(abical.Error) as e:
            abical.simulate(TRUTH, EIGHT, samples=-3)
        self.assertIn("--samples", str(e.exception))
        cols = abical.simulate(TRUTH, EIGHT, samples=5, sigma=0.0)
        self.assertTrue(np.all(np.isfinite(cols["vx"])))
        with self.assertRaises(abical.Error):
            abical.apply(r, np.zeros((1, 3)), row_sigma=[float("nan"), 0.0, 0.0])

    def test_non_utf8_names(self):
        data = os.path.join(os.fsencode(self.dir), b"d\xe9.csv")
        with open(D8, "rb") as f, open(data, "wb") as g:
            g.write(f.read())
        out = os.path.join(self.dir, "r.yaml")
        subprocess.run([CLI, "calibrate", EIGHT, data, "-o", out], check=True,
                       capture_output=True)
        with open(out, "rb") as f:
            text = f.read()
        self.assertNotIn(b"\xe9", text)
        self.assertIn(b"d\\\\xe9.csv", text)  # the text \xe9, in a YAML string
        r = abical.read_result(out)
        paths = [i["path"] for i in r.to_dict()["provenance"]["inputs"]]
        self.assertTrue(any(p.endswith("d\\xe9.csv") for p in paths), paths)
        self.assertEqual(abical.calibrate(EIGHT, data).K.shape, (3, 3))  # a bytes path
        # A raw byte in a hand-edited file: abical.Error or a result, never UnicodeDecodeError.
        with open(out, "ab") as f:
            f.write(b"warnings: [\"caf\xe9\"]\n")
        try:
            abical.read_result(out)
        except abical.Error:
            pass
        with self.assertRaises(abical.Error):
            abical.calibrate(EIGHT, os.path.join(os.fsencode(self.dir), b"n\xe9"))

    def test_edited_parameter_without_its_k_is_refused(self):
        out = os.path.join(self.dir, "r.yaml")
        cli("calibrate", EIGHT, D8, "-o", out)
        with open(out) as f:
            lines = f.read().splitlines(keepends=True)
        lines = [("  mis_xy: {value: 1.5707963267948966, " + ln.split(", ", 1)[1])
                 if ln.startswith("  mis_xy: {value:") else ln for ln in lines]
        with open(out, "w") as f:
            f.write("".join(lines))
        with self.assertRaises(abical.Error) as e:
            abical.read_result(out)
        self.assertIn("K does not match the parameters", str(e.exception))


class GilReleased(unittest.TestCase):
    """The fit runs with the GIL released: Python code on the main thread keeps
    running while another thread calibrates."""

    def test_main_thread_runs_python_during_a_fit(self):
        with tempfile.TemporaryDirectory() as tmp:
            csv = os.path.join(tmp, "big.csv")
            # 8 positions x 80000 samples (60 MB): a read and fit of about 0.2 s.
            text = abical._abical.simulate_text(EIGHT, True, TRUTH, True, 3, 80000, None)
            with open(csv, "w") as f:
                f.write(text)
            window = {}

            def fit():
                # The compiled call itself (no Python around it inside the window).
                window["start"] = time.perf_counter()
                window["text"] = abical._abical.calibrate_text(EIGHT, True, csv)
                window["end"] = time.perf_counter()

            ticks = []
            worker = threading.Thread(target=fit)
            worker.start()
            while worker.is_alive():
                ticks.append(time.perf_counter())
                sum(range(200))  # pure Python: needs the GIL
            worker.join()
        start, end = window["start"], window["end"]
        self.assertIn("abical_result", window["text"])
        self.assertGreater(end - start, 0.03, "the fit is too short to tell")
        # The middle 80 % of the call: with the GIL held for the whole call the
        # main thread could not run there at all.
        lo, hi = start + 0.1 * (end - start), end - 0.1 * (end - start)
        inside = [t for t in ticks if lo < t < hi]
        self.assertGreater(len(inside), 20, f"{len(inside)} main-thread steps during a "
                           f"{end - start:.3f} s fit")
        # Spread over the call, not a burst at one end.
        self.assertLess(max(b - a for a, b in zip([lo] + inside, inside + [hi])),
                        0.5 * (hi - lo))


if __name__ == "__main__":
    unittest.main(verbosity=2)

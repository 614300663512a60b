"""abical: calibration of accelerometer triads on two-axis turntables.

    import abical
    r = abical.calibrate("configs/eight_position.yaml", "datasets/abi_eight.csv")
    print(r.K, r.bias)
    print(r.parameters["scale_x"])        # (value, sigma)
    open("result.json", "w").write(r.to_json())

The library, not the CLI: every call goes through the C++ library that
`abical calibrate` uses, and a result holds the result-file text, so its
numbers are the CLI's to the last digit. Errors raise abical.Error with the
library's message (file:line: what). The GIL is released during fits.
"""
import json as _json
import os as _os
import tempfile as _tempfile

import numpy as _np

from . import _abical

Error = _abical.Error
__version__ = _abical.__version__

__all__ = ["Error", "Result", "calibrate", "read_result", "design", "simulate", "apply",
           "compare", "noise"]


def _text_or_path(x, what):
    """(text, is_path) for a config or truth given as a path or a dict."""
    if isinstance(x, (str, bytes, _os.PathLike)):
        return _os.fsencode(x), True  # bytes: any file name reaches the library
    if isinstance(x, dict):
        return _json.dumps(x), False  # JSON is YAML
    raise TypeError(f"{what}: expected a path or a dict, got {type(x).__name__}")


def _columns(data):
    """A mapping column -> 1-D array from a dict of arrays or a pandas DataFrame."""
    if hasattr(data, "to_dict") and hasattr(data, "columns"):  # a pandas DataFrame
        return {str(c): _np.asarray(data[c]) for c in data.columns}
    if isinstance(data, dict):
        return {str(k): _np.asarray(v) for k, v in data.items()}
    raise TypeError(f"data: expected a path, a dict of arrays or a DataFrame, got "
                    f"{type(data).__name__}")


def _write_csv(cols, path):
    """Columns as the CSV the library reads; numbers with 17 digits (exact)."""
    names = list(cols)
    if not names:
        raise Error("data: no columns")
    n = len(cols[names[0]])
    for k in names:
        if cols[k].ndim != 1 or len(cols[k]) != n:
            raise Error(f"data: column '{k}' is not a 1-D array of {n} rows")

    def cell(v):
        if isinstance(v, (float, _np.floating)):
            return repr(float(v))
        return _abical.csv_quote(str(v))  # a label with ',', '"', ';' reads back as itself

    with open(path, "w") as f:
        f.write(",".join(_abical.csv_quote(str(k)) for k in names) + "\n")
        for i in range(n):
            f.write(",".join(cell(cols[k][i]) for k in names) + "\n")


class Result:
    """A calibration result: the result file's content, as numpy arrays and a dict."""

    def __init__(self, text, source="<result>"):
        _abical.check_result(text, source)
        self._text = text
        self._dict = _json.loads(_abical.yaml_to_json(text, source))
        d = self._dict
        self.K = _np.array(d["K"], dtype=float)
        self.K_inv = _np.array(d["K_inv"], dtype=float)
        self.bias = _np.array(d["bias"], dtype=float)
        self.covariance = _np.array(d["covariance"]["estimated"], dtype=float)
        self.covariance_names = list(d["covariance"]["names"])
        self.parameters = {k: (float(v["value"]), float(v["sigma"]))
                           for k, v in d["parameters"].items()}
        self.model = d["model"]
        self.warnings = list(d.get("warnings") or [])

    def to_dict(self):
        """The result file as a dict (the JSON's content)."""
        return _json.loads(_json.dumps(self._dict))

    def to_yaml(self):
        """The result file text, as `abical calibrate -o result.yaml` writes it."""
        return self._text

    def to_json(self):
        """The result as JSON, as `abical calibrate -o result.json` writes it."""
        return _abical.yaml_to_json(self._text, "<result>")

    def __repr__(self):
        return f"<abical.Result model={self.model} parameters={len(self.parameters)}>"


def calibrate(config, data):
    """Fits a calibration. config: a path or a dict (the config file's sections);
    data: a path (positions CSV, continuous or tumble log), a dict of column ->
    numpy array (the CSV's columns: position, tilt_deg, rotary_deg, vx, vy, vz, ...),
    or a pandas DataFrame with those columns."""
    cfg, cfg_is_path = _text_or_path(config, "config")
    if isinstance(data, (str, bytes, _os.PathLike)):
        return Result(_abical.calibrate_text(cfg, cfg_is_path, _os.fsencode(data)))
    cols = _columns(data)
    with _tempfile.TemporaryDirectory() as tmp:
        path = _os.path.join(tmp, "data.csv")
        _write_csv(cols, path)
        return Result(_abical.calibrate_text(cfg, cfg_is_path, path))


def read_result(path):
    """A result file (YAML as written by abical calibrate), checked as every reader checks it."""
    path = _os.fspath(path)
    try:
        # Bytes that are not UTF-8 as \xNN text, as abical writes names
        # (the file then reads, or fails as abical.Error naming its line).
        with open(path, encoding="utf-8", errors="backslashreplace") as f:
            text = f.read()
    except OSError as e:
        raise Error(f"{path}: {e.strerror}") from None
    if text.lstrip().startswith("{"):
        raise Error(f"{path}: a JSON result; read_result reads the YAML result file")
    return Result(text, path)


def design(config):
    """The design analysis of the config's scheme for its model, as a dict (the
    content of `abical design CONFIG --format json`, without the optimiser's reference)."""
    cfg, is_path = _text_or_path(config, "config")
    return _json.loads(_abical.yaml_to_json(_abical.design_text(cfg, is_path), "<design>"))


def simulate(truth, config=None, seed=1, samples=None, sigma=None, path=None):
    """A simulated positions run (as `abical simulate`): a dict of numpy columns
    (position, tilt_deg, rotary_deg, time_s, vx, vy, vz); also written to `path` if given.
    truth: a truth file path or a dict of docs/model.md names; config: a path, a dict or None."""
    t, t_is_path = _text_or_path(truth, "truth")
    cfg, cfg_is_path = ("", False) if config is None else _text_or_path(config, "config")
    # None: the config's; given, checked as the CLI checks --samples and --sigma.
    text = _abical.simulate_text(cfg, cfg_is_path, t, t_is_path, int(seed),
                                 None if samples is None else int(samples),
                                 None if sigma is None else float(sigma))
    if path is not None:
        with open(path, "w") as f:
            f.write(text)
    lines = text.splitlines()
    names = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    out = {}
    for j, name in enumerate(names):
        vals = [r[j] for r in rows]
        out[name] = _np.array(vals) if name == "position" else _np.array(vals, dtype=float)
    return out


def apply(result, readings, row_sigma=None):
    """Readings (N x 3, output units) to specific force in g with sigma, and inclination
    and toolface in deg: a dict of numpy arrays. row_sigma: per-axis noise of one reading
    (default: the calibration's per-sample sigma)."""
    if not isinstance(result, Result):
        result = read_result(result)
    v = _np.atleast_2d(_np.asarray(readings, dtype=float))
    s = _np.full(3, -1.0) if row_sigma is None else _np.asarray(row_sigma, dtype=float)
    return _abical.apply(result.to_yaml(), v, s)


def compare(old, new, z_threshold=3.0):
    """The drift between two calibrations (as `abical compare`), as a dict."""
    old = old if isinstance(old, Result) else read_result(old)
    new = new if isinstance(new, Result) else read_result(new)
    text = _abical.compare_text(old.to_yaml(), new.to_yaml(), float(z_threshold))
    return _json.loads(_abical.yaml_to_json(text, "<compare>"))


def noise(path, rate_hz=0.0, longest_still=False):
    """The noise analysis of a static log (as `abical noise LOG [--rate HZ]
    [--longest-still]`, docs/noise.md): a dict with the file's keys; "noise" as in
    the file (per axis: white, bias_instability, random_walk, quantization, fit),
    "allan" per axis as numpy arrays (tau_s, m, adev, lo, hi, edf)."""
    text = _abical.noise_text(str(path), float(rate_hz), bool(longest_still))
    d = _json.loads(_abical.yaml_to_json(text, str(path)))
    allan = {}
    for axis, rows in d.get("allan", {}).items():
        allan[axis] = {k: _np.array([r[k] for r in rows], dtype=int if k == "m" else float)
                       for k in ("tau_s", "m", "adev", "lo", "hi", "edf")}
    d["allan"] = allan
    return d

#!/usr/bin/env bash
# `pip install --no-build-isolation .` into a throw-away venv (--system-site-packages:
# Debian's numpy, setuptools, wheel), then `import abical` and one calibration from the
# installed package. The CMake target is built in BUILD_DIR (already built by the suite:
# ABICAL_CMAKE_BUILD_DIR, see setup.py). Skips (exit 77) without venv or pip.
# Usage: pip_install_test.sh BUILD_DIR SOURCE_DIR PYTHON
set -euo pipefail
build="$(cd "$1" && pwd)"
src="$(cd "$2" && pwd)"
python="$3"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if ! "$python" -m venv --system-site-packages "$tmp/venv" >"$tmp/venv.log" 2>&1; then
  echo "skipped: '$python -m venv' failed (Debian: python3-venv):"; cat "$tmp/venv.log"
  exit 77
fi
if ! "$tmp/venv/bin/python" -m pip --version >/dev/null 2>&1; then
  echo "skipped: no pip in a venv of $python (Debian: python3-pip, python3-venv)"
  exit 77
fi
unset PYTHONPATH
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1
# Bounded below ctest's TIMEOUT, so that the trap above still removes the venv.
ABICAL_CMAKE_BUILD_DIR="$build" ABICAL_PIP_WORK_DIR="$tmp/work" timeout 480 \
  "$tmp/venv/bin/python" -m pip install --no-build-isolation --no-index --no-deps \
  --no-cache-dir -q "$src"
cd "$tmp"  # nothing named abical here: the import must find the installed package
timeout 60 "$tmp/venv/bin/python" - "$tmp/venv" "$src" <<'PY'
import os, sys
import abical
venv, src = sys.argv[1], sys.argv[2]
where = os.path.realpath(abical.__file__)
assert where.startswith(os.path.realpath(venv)), "abical imported from " + where
r = abical.calibrate(os.path.join(src, "configs", "eight_position.yaml"),
                     os.path.join(src, "datasets", "abi_eight.csv"))
value, sigma = r.parameters["scale_x"]
assert r.K.shape == (3, 3) and sigma > 0, (r.K, sigma)
print("pip_install_test: ok: abical %s from %s, scale_x %.9f +- %.2g"
      % (abical.__version__, os.path.dirname(where), value, sigma))
PY
"$tmp/venv/bin/python" -m pip uninstall -y -q abical

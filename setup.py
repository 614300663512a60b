"""Builds the abical Python package by building CMake's abical_python target (pyproject.toml).

`pip install --no-build-isolation .` runs build_ext below: it configures this source tree
into ABICAL_CMAKE_BUILD_DIR (default build-pip/cmake; Release, no tests or benchmarks, the
Python module on, for the Python that runs pip), builds the target abical_python (the same
target as python/CMakeLists.txt, abical linked in statically) and puts its _abical module
into the wheel beside python/abical/__init__.py. Pointing ABICAL_CMAKE_BUILD_DIR at an
already configured tree (e.g. build/) only builds the target there; that tree's Python
(Python3_EXECUTABLE) must be the one pip runs. CMAKE_ARGS adds options to a new configure;
CMAKE_BUILD_PARALLEL_LEVEL sets the build's jobs, as for any CMake build.
"""
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
# setuptools' own scratch (build/, *.egg-info) kept out of CMake's build/ folder.
WORK = os.path.abspath(os.environ.get("ABICAL_PIP_WORK_DIR", os.path.join(ROOT, "build-pip")))
os.makedirs(WORK, exist_ok=True)


def version():
    """The project's version, from CMakeLists.txt's project() (one place)."""
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        m = re.search(r"project\(abical VERSION ([0-9.]+)", f.read())
    if not m:
        raise RuntimeError("CMakeLists.txt: no 'project(abical VERSION x.y.z'")
    return m.group(1)


class CMakeBuild(build_ext):
    """build_ext that builds the CMake target instead of compiling sources itself."""

    def run(self):
        for ext in self.extensions:
            self.build_cmake(ext)

    def build_cmake(self, ext):
        tree = os.path.abspath(os.environ.get("ABICAL_CMAKE_BUILD_DIR",
                                              os.path.join(WORK, "cmake")))
        if not os.path.exists(os.path.join(tree, "CMakeCache.txt")):
            configure = ["cmake", "-S", ROOT, "-B", tree, "-DCMAKE_BUILD_TYPE=Release",
                         "-DABICAL_BUILD_TESTS=OFF", "-DABICAL_BUILD_BENCH=OFF",
                         "-DABICAL_PYTHON=ON", "-DPython3_EXECUTABLE=" + sys.executable]
            configure += shlex.split(os.environ.get("CMAKE_ARGS", ""))
            subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", tree, "--target", "abical_python"], check=True)
        built = glob.glob(os.path.join(tree, "python", "abical", "_abical*.so"))
        if len(built) != 1:
            raise RuntimeError("%s/python/abical: expected one _abical*.so after the build, "
                               "found %d" % (tree, len(built)))
        dest = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        shutil.copyfile(built[0], dest)
        shutil.copymode(built[0], dest)


setup(
    version=version(),
    ext_modules=[Extension("abical._abical", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    options={"build": {"build_base": os.path.join(WORK, "setuptools")},
             "egg_info": {"egg_base": WORK}},
)

"""Builds and installs the Python module helitrack with the project's CMake build (docs/python.md).

    /usr/bin/python3 -m pip install --no-build-isolation .       # into a venv, or with --user
    /usr/bin/python3 setup.py build_ext --inplace                 # the same build without pip

The extension is the CMake target helitrack_python, configured for the interpreter that runs this script
(Python3_EXECUTABLE = sys.executable), without the tests and benchmarks. Nothing is downloaded: the C++ libraries come
from Debian (scripts/install-deps.sh). CMAKE_ARGS adds configure options, e.g. CMAKE_ARGS="-DHELITRACK_WERROR=ON".
"""
import os
import pathlib
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent
VERSION = re.search(r"project\(helitrack VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text()).group(1)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        target = pathlib.Path(self.get_ext_fullpath(ext.name)).resolve()
        build_dir = pathlib.Path(self.build_temp).resolve() / "cmake"
        configure = ["cmake", "-S", str(ROOT), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release",
                     "-DHELITRACK_PYTHON=ON", "-DHELITRACK_BUILD_TESTS=OFF", "-DHELITRACK_BUILD_BENCH=OFF",
                     f"-DPython3_EXECUTABLE={sys.executable}"]
        if shutil.which("ninja"):
            configure += ["-G", "Ninja"]
        if shutil.which("ccache"):
            configure += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"]
        configure += shlex.split(os.environ.get("CMAKE_ARGS", ""))
        subprocess.run(configure, check=True)
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "helitrack_python", "-j",
                        str(os.cpu_count() or 1)], check=True)
        built = list((build_dir / "python" / "helitrack").glob("_helitrack*.so"))
        if len(built) != 1:
            raise RuntimeError(f"expected one _helitrack*.so in {build_dir / 'python' / 'helitrack'}, got {built}")
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    name="helitrack",
    version=VERSION,
    description="MPC + backstepping trajectory tracking for small unmanned helicopters (C++ library, Python module)",
    python_requires=">=3.8",
    install_requires=["numpy"],
    extras_require={"dataframe": ["pandas"]},
    packages=["helitrack"],
    package_dir={"helitrack": "python/helitrack"},
    ext_modules=[CMakeExtension("helitrack._helitrack")],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)

"""Builds and packs the Python package boundcheck (docs/python.md, "Installing").

    python3 -m pip install --no-build-isolation .

The pure-Python files come from python/boundcheck/; the extension boundcheck._boundcheck
is the CMake target boundcheck_python, built for the interpreter that runs pip
(-DPython3_EXECUTABLE) in a build folder of its own with the C++ tests off (ccache when
it is on PATH). Environment:

  BOUNDCHECK_CMAKE_BUILD_DIR   an existing, configured build folder to build the target
                               in (its interpreter must have this one's ABI: the
                               extension's suffix is checked); the tests use the
                               repository's build folder, so that nothing is compiled
  BOUNDCHECK_CMAKE_ARGS        more arguments for the configure step of a new folder
  CMAKE_BUILD_PARALLEL_LEVEL   the build's jobs (default: every core)

setuptools writes its own build files under the temporary folder
(BOUNDCHECK_SETUPTOOLS_BUILD to choose), never into the CMake folder build/.
"""
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE_DIR = os.path.dirname(os.path.abspath(__file__))


def version():
    with open(os.path.join(SOURCE_DIR, "CMakeLists.txt")) as f:
        return re.search(r"project\(boundcheck VERSION ([0-9.]+)", f.read()).group(1)


class CMakeBuild(build_ext):
    """build_ext that builds the extension with CMake (the target boundcheck_python)."""

    def build_extension(self, ext):
        build_dir = os.environ.get("BOUNDCHECK_CMAKE_BUILD_DIR")
        if build_dir:
            build_dir = os.path.abspath(build_dir)
            if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
                sys.exit(f"setup.py: BOUNDCHECK_CMAKE_BUILD_DIR={build_dir} is no configured "
                         "CMake build folder")
        else:
            build_dir = os.path.abspath(os.path.join(self.build_temp, "cmake"))
            if not os.path.exists(os.path.join(build_dir, "CMakeCache.txt")):
                configure = ["cmake", "-S", SOURCE_DIR, "-B", build_dir,
                             "-DCMAKE_BUILD_TYPE=Release", f"-DPython3_EXECUTABLE={sys.executable}",
                             "-DBOUNDCHECK_PYTHON=ON", "-DBOUNDCHECK_BUILD_TESTS=OFF",
                             "-DBOUNDCHECK_BUILD_BENCHES=OFF", "-DBOUNDCHECK_INSTALL=OFF"]
                if shutil.which("ninja"):
                    configure += ["-G", "Ninja"]
                if shutil.which("ccache"):
                    configure += ["-DCMAKE_CXX_COMPILER_LAUNCHER=ccache",
                                  "-DCMAKE_C_COMPILER_LAUNCHER=ccache"]
                configure += shlex.split(os.environ.get("BOUNDCHECK_CMAKE_ARGS", ""))
                subprocess.run(configure, check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", build_dir, "--target", "boundcheck_python", "-j", jobs],
                       check=True)
        suffix = sysconfig.get_config_var("EXT_SUFFIX")
        built = os.path.join(build_dir, "python", "boundcheck", "_boundcheck" + suffix)
        if not os.path.exists(built):
            found = glob.glob(os.path.join(build_dir, "python", "boundcheck", "_boundcheck*"))
            sys.exit(f"setup.py: the build made {found or 'no extension'}, but this interpreter "
                     f"({sys.executable}) imports _boundcheck{suffix}: configure that folder "
                     "with -DPython3_EXECUTABLE=" + sys.executable)
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built, target)


build_base = os.environ.get("BOUNDCHECK_SETUPTOOLS_BUILD") or os.path.join(
    tempfile.gettempdir(), f"boundcheck-setuptools-{os.getuid()}")
os.makedirs(build_base, exist_ok=True)

setup(
    name="boundcheck",
    version=version(),
    description="The explicit bounds, the Monte Carlo of Algorithm 1 and the checks of its claims",
    packages=["boundcheck"],
    package_dir={"": "python"},
    ext_modules=[Extension("boundcheck._boundcheck", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.8",  # tomllib (3.11) or tomli for TOML text
    install_requires=["numpy"],
    options={"build": {"build_base": build_base},
             "egg_info": {"egg_base": build_base}},
    zip_safe=False,
)

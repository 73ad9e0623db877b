"""`pip install .`: the package python/xmrsim with its compiled core built by the project's own
CMake build (target xmrsim_python, the libraries it links; no tests or benchmarks).

XMRSIM_CMAKE_BUILD_DIR: build there (an existing tree is reused: only what changed is rebuilt);
default: a fresh tree in setuptools' temporary build folder. XMRSIM_CMAKE_ARGS: extra -D options.
"""
import os
import re
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))


def version():
    text = open(os.path.join(HERE, "CMakeLists.txt")).read()
    return re.search(r"project\(xmrsim VERSION ([0-9.]+)", text).group(1)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.environ.get("XMRSIM_CMAKE_BUILD_DIR") or os.path.join(
            os.path.abspath(self.build_temp), "cmake")
        configure = ["cmake", "-S", HERE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                     f"-DPython3_EXECUTABLE={sys.executable}", "-DXMR_PYTHON=ON"]
        if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
            configure += ["-DXMR_BUILD_TESTS=OFF", "-DXMR_BUILD_BENCH=OFF"]
            if shutil.which("ninja"):
                configure += ["-G", "Ninja"]
        configure += shlex.split(os.environ.get("XMRSIM_CMAKE_ARGS", ""))
        subprocess.run(configure, check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
        subprocess.run(["cmake", "--build", build, "--target", "xmrsim_python", "-j", jobs],
                       check=True)
        built = os.path.join(build, "python", "xmrsim")
        core = [f for f in os.listdir(built) if f.startswith("_core.") and f.endswith(".so")]
        if len(core) != 1:
            sys.exit(f"setup.py: expected one compiled core in {built}, found {core}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(built, core[0]), target)


setup(
    version=version(),
    packages=["xmrsim"],
    package_dir={"": "python"},
    package_data={"xmrsim": ["__init__.pyi", "py.typed"]},
    ext_modules=[Extension("xmrsim._core", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    zip_safe=False,
)

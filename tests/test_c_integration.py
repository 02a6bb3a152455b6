"""generated/c drops into a user's build: CMake target, pkg-config file, Makefile fragment."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import C_DIR

CONSUMER = r"""
#include <stdio.h>
#include "delta_model.h"
#include "deltaf_model.h"

int main(void) {
    const delta_params p = {0.330, 0.125, 0.420, 1.055, 3.594, 0.0,
                            1.05, 3.696, 0.226, 0.626175, 2.0 / 3.0, 9.81};
    const double q[3] = {0.2, 0.3, 0.4};
    double x[3];
    int status = delta_fk(&p, q, x);
    printf("%d %.12f %.12f %.12f\n", status, x[0], x[1], x[2]);
    return status;
}
"""


def _run(cmd, cwd=None):
    try:
        return subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=cwd)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"{' '.join(map(str, exc.cmd))} failed:\n{exc.stdout}\n{exc.stderr}")


def _check_output(stdout: str, model) -> None:
    status, *x = stdout.split()
    assert status == "0"
    p = (0.330, 0.125, 0.420, 1.055, 3.594, 0.0, 1.05, 3.696, 0.226, 0.626175, 2 / 3, 9.81)
    np.testing.assert_allclose(np.array(x, float), model.fk(p, [0.2, 0.3, 0.4]), atol=1e-11)


#: These tests check the plumbing (targets, include folders, installed files), not
#: the optimiser: CMake's empty build type adds no -O flag, which compiles the
#: kernels several times faster (test_c_vs_numpy and `deltagen check` test them at -O2).
PLUMBING_BUILD = ["-DCMAKE_BUILD_TYPE="]

needs_cmake = pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed")


@needs_cmake
def test_cmake_consumer_links_the_static_library_target(tmp_path, model):
    src = tmp_path / "consumer"
    src.mkdir()
    (src / "main.c").write_text(CONSUMER)
    (src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(consumer C)\n"
        f'add_subdirectory("{C_DIR}" delta_kernels)\n'
        "add_executable(app main.c)\n"
        "target_link_libraries(app PRIVATE deltagen::kernels)\n")
    build = tmp_path / "build"
    _run(["cmake", "-S", str(src), "-B", str(build), *PLUMBING_BUILD])
    _run(["cmake", "--build", str(build)])
    _check_output(_run([str(build / "app")]).stdout, model)


@pytest.fixture(scope="module")
def installed_prefix(tmp_path_factory) -> Path:
    """The library configured with CMake's default prefix, then installed with
    ``cmake --install --prefix`` into a temporary folder and moved elsewhere: the
    installed files must name neither /usr/local nor the folder they were installed to."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake not installed")
    root = tmp_path_factory.mktemp("install")
    build, first = root / "lib-build", root / "first-prefix"
    _run(["cmake", "-S", str(C_DIR), "-B", str(build), *PLUMBING_BUILD])
    _run(["cmake", "--build", str(build)])
    _run(["cmake", "--install", str(build), "--prefix", str(first)])
    moved = root / "moved-prefix"
    first.rename(moved)
    return moved


def test_installed_library_is_found_by_pkg_config(tmp_path, model, installed_prefix):
    if shutil.which("pkg-config") is None:
        pytest.skip("pkg-config not installed")
    pcdir = next(installed_prefix.rglob("delta_kernels.pc")).parent
    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "delta_kernels"],
                           check=True, capture_output=True, text=True,
                           env={"PKG_CONFIG_PATH": str(pcdir), "PATH": "/usr/bin:/bin"}
                           ).stdout.split()
    include = [f for f in flags if f.startswith("-I")]
    assert include and Path(include[0][2:], "delta_model.h").is_file(), flags
    (tmp_path / "main.c").write_text(CONSUMER)
    exe = tmp_path / "app"
    _run(["cc", "-std=c99", str(tmp_path / "main.c"), "-o", str(exe), *flags])
    _check_output(_run([str(exe)]).stdout, model)


def test_installed_cmake_package_gives_the_imported_target(tmp_path, model, installed_prefix):
    """find_package(deltagen_kernels 1.0) finds deltagen::kernels; the version file
    refuses a request for version 2."""
    src = tmp_path / "consumer"
    src.mkdir()
    (src / "main.c").write_text(CONSUMER)
    (src / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(consumer C)\n"
        "find_package(deltagen_kernels 2.0 QUIET)\n"
        "if(deltagen_kernels_FOUND)\n"
        "  message(FATAL_ERROR \"version 2.0 accepted\")\n"
        "endif()\n"
        "find_package(deltagen_kernels 1.0 REQUIRED)\n"
        "add_executable(app main.c)\n"
        "target_link_libraries(app PRIVATE deltagen::kernels)\n")
    build = tmp_path / "build"
    _run(["cmake", "-S", str(src), "-B", str(build), *PLUMBING_BUILD,
          f"-DCMAKE_PREFIX_PATH={installed_prefix}"])
    _run(["cmake", "--build", str(build)])
    _check_output(_run([str(build / "app")]).stdout, model)


def test_makefile_fragment_builds_a_consumer(tmp_path, model):
    (tmp_path / "main.c").write_text(CONSUMER)
    (tmp_path / "Makefile").write_text(
        f"include {C_DIR}/delta_kernels.mk\n"
        "app: main.c $(DELTA_KERNELS_SRC)\n"
        "\t$(CC) $(DELTA_KERNELS_CFLAGS) -o $@ $^ $(DELTA_KERNELS_LIBS)\n")  # no -O: plumbing
    _run(["make", "-s", "app"], cwd=tmp_path)
    _check_output(_run([str(tmp_path / "app")]).stdout, model)
    assert not list(C_DIR.glob("*.o")), "the fragment must not write into generated/c"

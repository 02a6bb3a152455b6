"""The installable package: the wheel carries its data, the installed layout finds it,
the command line starts without the optional extras, export-c copies the C library."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import pytest

from deltagen import locations

from deltagen.cli import app as cli

from deltagen.cli import export as cli_export

REPO = Path(__file__).resolve().parents[1]
#: The repository folders that the wheel carries as deltagen/data/<name>.
DATA_FOLDERS = ("robots", "templates", "generated")
#: Packages of the extras: the installed tool must start without any of them.
EXTRA_PACKAGES = ("sympy", "casadi", "jinja2", "matplotlib", "mujoco", "scipy", "toppra")


def _tracked(folder: str) -> list[str]:
    """Files of ``folder`` that git tracks (what a fresh clone has), relative to REPO."""
    res = subprocess.run(["git", "-C", str(REPO), "ls-files", "--", folder],
                         check=True, capture_output=True, text=True)
    return res.stdout.split()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """A wheel built from a copy of the tracked sources (no stale build/ of the clone)."""
    if shutil.which("git") is None:
        pytest.skip("git not installed")
    root = tmp_path_factory.mktemp("wheel")
    src = root / "src"
    for name in _tracked("pyproject.toml") + _tracked("generator") + [
            f for d in DATA_FOLDERS for f in _tracked(d)]:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / name, src / name)
    res = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                          "--disable-pip-version-check", "-w", str(root / "dist"), str(src)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    (path,) = (root / "dist").glob("deltagen-*.whl")
    return path


def test_wheel_carries_presets_templates_and_generated_kernels(wheel):
    """Every tracked file of robots/, templates/, generated/ is in the wheel, byte for byte."""
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        for folder in DATA_FOLDERS:
            files = _tracked(folder)
            assert files, folder
            for name in files:
                inside = f"deltagen/data/{name}"
                assert inside in names, f"{inside} missing from {wheel.name}"
                assert zf.read(inside) == (REPO / name).read_bytes(), inside
    kinds = {Path(n).suffix for n in names if n.startswith("deltagen/data/generated/")}
    assert {".c", ".h", ".py", ".json", ".txt"} <= kinds, kinds


def test_wheel_carries_every_module_of_the_package(wheel):
    """pyproject.toml lists the packages by name: a new subpackage must be added there."""
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    modules = [f for f in _tracked("generator/deltagen") if f.endswith(".py")]
    assert modules
    missing = [m for m in modules if m.removeprefix("generator/") not in names]
    assert not missing, f"not in the wheel (add the package to pyproject.toml): {missing}"


def test_wheel_requires_numpy_only(wheel):
    with zipfile.ZipFile(wheel) as zf:
        meta = zf.read("deltagen-0.1.0.dist-info/METADATA").decode()
    required = [line.split(":", 1)[1].strip() for line in meta.splitlines()
                if line.startswith("Requires-Dist:") and "extra ==" not in line]
    assert sorted(r.split(">")[0].split(";")[0].strip() for r in required) == ["numpy", "tomli"]
    assert "python_version < \"3.11\"" in next(r for r in required if r.startswith("tomli"))
    assert "Requires-Python: >=3.10" in meta


# A meta-path finder that hides the extras: the child process behaves as an
# installation without them.
_HIDE_EXTRAS = """
import sys
class _Hide:
    def find_spec(self, name, path=None, target=None):
        if name.partition('.')[0] in {hidden!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, _Hide())
"""


def _run_installed(site: Path, cwd: Path, code: str) -> subprocess.CompletedProcess:
    """Run ``code`` with the unpacked wheel ``site`` first on the path and the extras hidden."""
    prelude = _HIDE_EXTRAS.format(hidden=EXTRA_PACKAGES)
    return subprocess.run([sys.executable, "-c", prelude + code], cwd=cwd,
                          env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def site(wheel, tmp_path_factory) -> Path:
    """The wheel unpacked as a site-packages folder (what pip install puts there)."""
    out = tmp_path_factory.mktemp("site")
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(out)
    return out


def test_installed_layout_finds_its_data_without_the_extras(site, tmp_path):
    res = _run_installed(site, tmp_path, """
from deltagen import locations
from deltagen.checking import runtime
from deltagen.api import Delta
assert not locations.is_source_checkout()
robot = Delta.from_preset("autonox_rl5")
x = robot.fk([0.2, 0.3, 0.4])
print(runtime.GENERATED_DIR, locations.presets_dir(), locations.templates_dir(), *x)
""")
    assert res.returncode == 0, res.stderr
    generated, presets, templates, *x = res.stdout.split()
    for path, name in ((generated, "generated"), (presets, "robots"), (templates, "templates")):
        assert Path(path) == site / "deltagen" / "data" / name
    from deltagen.api import Delta
    assert [float(v) for v in x] == pytest.approx(
        list(Delta.from_preset("autonox_rl5").fk([0.2, 0.3, 0.4])), abs=1e-15)


@pytest.mark.parametrize("args, code, needle", [
    (["presets"], 0, "autonox_rl5"),
    (["export-c", "--print-dir"], 0, "deltagen/data/generated/c"),
    (["generate", "--out", "g"], 2, "pip install 'deltagen[generate]'"),
    (["export-casadi", "--models", "lumped"], 2, "pip install 'deltagen[generate]'"),
    (["cycle", "--preset", "autonox_rl5"], 2, "pip install 'deltagen[generate]'"),
    (["report"], 2, "pip install 'deltagen[generate]'"),
    (["figure", "mass-matrix"], 2, "pip install 'deltagen[figures]'"),
    (["workspace"], 2, "pip install 'deltagen[figures]'"),
])
def test_installed_cli_starts_without_the_extras(site, tmp_path, args, code, needle):
    res = _run_installed(site, tmp_path, f"from deltagen.cli.app import main; "
                         f"raise SystemExit(main({args!r}))")
    assert res.returncode == code, res.stderr
    assert "Traceback" not in res.stderr
    assert needle in (res.stdout if code == 0 else res.stderr), (res.stdout, res.stderr)
    assert not (tmp_path / "g").exists()


def test_installed_generate_needs_out_and_never_overwrites_the_package(site, tmp_path):
    """With the extras present, generate from an installed package still wants --out."""
    res = subprocess.run([sys.executable, "-c", "from deltagen.cli.app import main; "
                          "raise SystemExit(main(['generate']))"], cwd=tmp_path,
                         env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
                         capture_output=True, text=True)
    assert res.returncode == 2 and "generate needs --out DIR" in res.stderr, res.stderr


def test_source_checkout_uses_the_repository_folders():
    assert locations.is_source_checkout()
    assert locations.presets_dir() == REPO / "robots"
    assert locations.templates_dir() == REPO / "templates"
    assert locations.generated_dir() == REPO / "generated"


def test_version_comes_from_the_package_metadata(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"deltagen {metadata.version('deltagen')}"


def test_export_c_copies_the_library_and_refuses_to_clobber(tmp_path, capsys):
    dest = tmp_path / "vendor" / "delta"
    assert cli.main(["export-c", str(dest)]) == 0
    shipped = cli_export.shipped_c_dir()
    assert sorted(p.name for p in dest.iterdir()) == sorted(p.name for p in shipped.iterdir()
                                                            if p.is_file())
    for p in dest.iterdir():
        assert p.read_bytes() == (shipped / p.name).read_bytes(), p.name
    assert cli.main(["export-c", str(dest)]) == 0  # identical files: nothing to refuse
    (dest / "CMakeLists.txt").write_text("project(mine)\n")
    capsys.readouterr()
    assert cli.main(["export-c", str(dest)]) == 2
    err = capsys.readouterr().err
    assert "would overwrite CMakeLists.txt" in err and "--force" in err
    assert (dest / "CMakeLists.txt").read_text() == "project(mine)\n"
    assert cli.main(["export-c", "--force", str(dest)]) == 0
    assert (dest / "CMakeLists.txt").read_bytes() == (shipped / "CMakeLists.txt").read_bytes()


def test_export_c_print_dir_names_the_shipped_library(capsys):
    assert cli.main(["export-c", "--print-dir"]) == 0
    assert Path(capsys.readouterr().out.strip()) == locations.generated_dir() / "c"


def test_generate_models_named_for_help_match_the_pipeline():
    from deltagen.emission import pipeline as generate
    assert cli.GENERATE_MODELS == tuple(generate.MODELS)


def test_manifest_records_no_python_version():
    """Generation gives the same bytes on every supported Python: nothing in the
    manifest depends on the interpreter."""
    manifest = json.loads((REPO / "generated" / "manifest.json").read_text(encoding="utf-8"))
    assert set(manifest) == {"generator", "input_sha256", "tools"}
    assert "numpy" not in manifest["tools"]

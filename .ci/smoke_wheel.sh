#!/usr/bin/env bash
# Smoke test of an installed wheel: a fresh venv of PYTHON gets WHEEL (NumPy
# only, versions from constraints.txt), and the tool runs from an unrelated
# folder, where no robots/, templates/ or generated/ of the clone can help.
#
#   .ci/smoke_wheel.sh dist/deltagen-0.1.0-py3-none-any.whl python3.12
set -euo pipefail
[ "$#" -eq 2 ] || { echo "usage: $0 WHEEL PYTHON" >&2; exit 2; }
wheel=$(realpath "$1")
python=$2
constraints=$(realpath "$(dirname "$0")/../constraints.txt")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$python" -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    -c "$constraints" "$wheel"
bin=$work/venv/bin
cd "$work"

"$bin/deltagen" --version
"$bin/deltagen" presets
"$bin/deltagen" check --preset autonox_rl5 | tail -n 3
"$bin/deltagen" export-c --print-dir
"$bin/deltagen" export-c "$work/c" >/dev/null
test -f "$work/c/CMakeLists.txt" -a -f "$work/c/delta_model.c"
"$bin/python" -c '
import numpy as np
from deltagen.api import Delta
robot = Delta.from_preset("autonox_rl5")
q = np.array([0.2, 0.3, 0.4])
x = robot.fk(q)
assert np.allclose(robot.ik(x), q, atol=1e-12), (robot.ik(x), q)
print("Delta.from_preset: fk", x, "ik round trip ok")
'
# Without the generate extra, generation says what to install.
if "$bin/deltagen" generate --out "$work/g" 2>"$work/err"; then
    echo "generate ran without the generate extra" >&2; exit 1
fi
grep -q "pip install 'deltagen\[generate\]'" "$work/err" || { cat "$work/err" >&2; exit 1; }
echo "smoke test of $(basename "$wheel") on $("$bin/python" -V): ok"

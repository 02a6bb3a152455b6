# Set-up and the everyday commands.  `make generate` creates .venv with the
# generation tools only; `make test` adds the test tools.  Both install the
# project editable, with the exact versions of constraints.txt.
#
#   make generate                  regenerate generated/
#   make test                      the whole suite (and the sanitized C tests)
#   make test PYTHON=python3.12    the same on another interpreter (3.10 to 3.13)
#   make wheel                     dist/deltagen-*.whl, presets and kernels inside
PYTHON ?= python3
VENV := .venv
CONSTRAINTS := constraints.txt
# --no-compile: Python compiles only the modules it imports, when it first does
# (byte-compiling all of SymPy and CasADi up front is most of pip's time).
PIP_INSTALL := $(VENV)/bin/python -m pip install --quiet --disable-pip-version-check \
               --no-compile -c $(CONSTRAINTS)
GENERATE_STAMP := $(VENV)/.deltagen-generate
TEST_STAMP := $(VENV)/.deltagen-test
PYTEST_WORKERS := -n auto --dist loadfile

.PHONY: generate test check bench wheel clean-venv

# A .venv left by another interpreter, or one whose python no longer runs (a
# failed first attempt, a removed interpreter), is removed and built again.
PY_VERSION = import sys; print("%d.%d" % sys.version_info[:2])
WANT_PY := $(shell $(PYTHON) -c '$(PY_VERSION)' 2>/dev/null)
ifneq ($(wildcard $(VENV)),)
HAVE_PY := $(shell $(VENV)/bin/python -c '$(PY_VERSION)' 2>/dev/null)
ifneq ($(HAVE_PY),$(WANT_PY))
ifneq ($(WANT_PY),)
$(info $(VENV): $(if $(HAVE_PY),made by Python $(HAVE_PY),its python does not start), \
       PYTHON=$(PYTHON) is $(WANT_PY): removing $(VENV) to build it again)
$(shell rm -rf $(VENV))
endif
endif
endif

$(VENV)/bin/python:
	@test -n "$(WANT_PY)" || { echo "PYTHON=$(PYTHON) does not run: give PYTHON=python3.X (3.10 to 3.13)" >&2; exit 2; }
	$(PYTHON) -m venv $(VENV)

$(GENERATE_STAMP): pyproject.toml $(CONSTRAINTS) | $(VENV)/bin/python
	$(PIP_INSTALL) -e '.[generate]'
	touch $@

$(TEST_STAMP): $(GENERATE_STAMP)
	$(PIP_INSTALL) -e '.[test]'
	touch $@

generate: $(GENERATE_STAMP)
	$(VENV)/bin/deltagen generate

# The whole suite on every core (pytest-xdist; each test file stays on one worker,
# so a file's module fixtures are built once), then the C tests once more with the library built under
# AddressSanitizer and UndefinedBehaviorSanitizer (runtimes preloaded into Python).
SANITIZED_TESTS := tests/test_c_vs_numpy.py tests/test_status.py tests/test_variants.py \
                   tests/test_fuzz.py::test_sanitized_build_is_instrumented \
                   tests/test_accuracy.py::test_batch_with_overlapping_arrays_is_in_place_or_refused \
                   "tests/test_accuracy.py::test_ok_implies_within_the_bound_near_both_singularities[rod]"
test: $(TEST_STAMP)
	$(VENV)/bin/python -m pytest -q -rs $(PYTEST_WORKERS)
	LD_PRELOAD="$$(gcc -print-file-name=libasan.so) $$(gcc -print-file-name=libubsan.so)" \
	ASAN_OPTIONS=detect_leaks=0 \
	$(VENV)/bin/python -m pytest -q -rs -p no:cacheprovider $(PYTEST_WORKERS) --c-sanitize $(SANITIZED_TESTS)

check: $(GENERATE_STAMP)
	$(VENV)/bin/deltagen check

# The benchmark (bench/): writes bench/results.md, a few minutes on two cores.
bench: $(TEST_STAMP)
	$(VENV)/bin/deltagen bench --out bench/results.md

# A wheel carrying the presets, the templates and the emitted C and NumPy kernels.
# PIP_CONSTRAINT, unlike -c, also pins setuptools in pip's build environment.
wheel: | $(VENV)/bin/python
	rm -rf build dist
	PIP_CONSTRAINT=$(CONSTRAINTS) $(VENV)/bin/python -m pip wheel --quiet \
	    --disable-pip-version-check --no-deps -w dist .

clean-venv:
	rm -rf $(VENV)

# The two set-up commands of the README: `make generate` and `make test`.
# Both create .venv on a fresh machine and install the project (editable) into it.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.deltagen-installed

.PHONY: generate test check bench clean-venv

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
	touch $(STAMP)

generate: $(STAMP)
	$(VENV)/bin/deltagen generate

# The whole suite, then the C tests once more with the library built under
# AddressSanitizer and UndefinedBehaviorSanitizer (runtimes preloaded into Python).
SANITIZED_TESTS := tests/test_c_vs_numpy.py tests/test_status.py tests/test_variants.py \
                   tests/test_fuzz.py::test_sanitized_build_is_instrumented \
                   tests/test_accuracy.py::test_batch_with_overlapping_arrays_is_in_place_or_refused \
                   "tests/test_accuracy.py::test_ok_implies_within_the_bound_near_both_singularities[rod]"
test: $(STAMP)
	$(VENV)/bin/python -m pytest -q -rs
	LD_PRELOAD="$$(gcc -print-file-name=libasan.so) $$(gcc -print-file-name=libubsan.so)" \
	ASAN_OPTIONS=detect_leaks=0 \
	$(VENV)/bin/python -m pytest -q -rs -p no:cacheprovider --c-sanitize $(SANITIZED_TESTS)

check: $(STAMP)
	$(VENV)/bin/deltagen check

# The benchmark (bench/): writes bench/results.md, a few minutes on two cores.
bench: $(STAMP)
	$(VENV)/bin/deltagen bench --out bench/results.md

clean-venv:
	rm -rf $(VENV)

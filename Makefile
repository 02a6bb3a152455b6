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

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q

check: $(STAMP)
	$(VENV)/bin/deltagen check

# Benchmark of issue 7 (bench/): writes bench/results.md, a few minutes on two cores.
bench: $(STAMP)
	$(VENV)/bin/deltagen bench

clean-venv:
	rm -rf $(VENV)

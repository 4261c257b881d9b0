# The two commands of the README's quick start. Each makes the virtual environment
# it needs (.venv, with drake_osc installed in editable mode) on first use.
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= out/experiments/tracking_tables

.PHONY: run test clean

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

run: $(VENV)/.installed
	$(VENV)/bin/drake-osc experiment tracking_tables --out $(OUT)

test: $(VENV)/.installed
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) out

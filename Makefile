# The two commands of the README's quick start, and `docs`. Each makes the
# virtual environment it needs (.venv, with drake_osc installed in editable mode)
# on first use.
VENV := .venv
PY := $(VENV)/bin/python
OUT ?= out/experiments/tracking_tables
DOCS_OUT ?= docs/_build

.PHONY: run test docs clean

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

run: $(VENV)/.installed
	$(VENV)/bin/drake-osc experiment tracking_tables --out $(OUT)

# pytest-xdist: one worker per core (-n auto), each taking the next test
# when idle (--dist worksteal: the suite's tests last from milliseconds to a
# minute, and xdist's default schedule can leave one core idle at the end).
# Clean clones on 2 cores, one run each: 8 min 9 s for 401ab10 with the
# default schedule (14 min 13 s of CPU), 7 min 33 s for 7b1c57a with
# worksteal (13 min 43 s of CPU).
test: $(VENV)/.installed
	$(PY) -m pytest -q -n auto --dist worksteal

# The API reference, from the docstrings: $(DOCS_OUT)/index.html opens on the
# package's overview (drake_osc/__init__.py). The pages of an earlier build are
# removed first (only those: DOCS_OUT may hold other files). pdoc imports every
# module, so a module that fails to import fails this. docs/templates shows each
# docstring as written (plain text, not Markdown). The data packages
# drake_osc.models and drake_osc.diagrams have no __init__.py: pdoc skips them.
docs: $(VENV)/.installed
	rm -rf $(DOCS_OUT)/index.html $(DOCS_OUT)/search.js $(DOCS_OUT)/drake_osc.html \
		$(DOCS_OUT)/drake_osc
	$(PY) -m pdoc --template-directory docs/templates --output-directory $(DOCS_OUT) \
		drake_osc

clean:
	rm -rf $(VENV) out docs/_build

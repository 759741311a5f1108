# Every target bootstraps the virtual environment itself (a fresh clone needs nothing else).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
OUT    ?= out

.PHONY: test test-slow report demo bench validate sweep regress clean venv

venv: $(STAMP)

# Byte code is written on first import (a sandbox may set PYTHONDONTWRITEBYTECODE, and
# then every test worker would compile every module it imports, every run): only the
# modules that run get compiled, instead of all of site-packages at install.
export PYTHONDONTWRITEBYTECODE :=

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --no-compile --disable-pip-version-check -e '.[dev]'
	touch $(STAMP)

# make test: the fast set on both cores (< 3 min on a fresh machine, install included);
# make test-slow: the long accuracy and rendering runs (CI runs both).
test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -q -n 2 -m "not slow"

test-slow: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -q -n 2 -m slow

report: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/roadclass report --out $(OUT)

demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/roadclass demo --out $(OUT)

validate: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/roadclass validate paper_a_to_h --out $(OUT)
	MPLBACKEND=Agg $(VENV)/bin/roadclass validate curvy_road --out $(OUT)
	MPLBACKEND=Agg $(VENV)/bin/roadclass validate mountain_road --out $(OUT)

sweep: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/roadclass sweep default --workers 2 --out $(OUT)/sweeps/default

regress: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/roadclass regress --quiet --out $(OUT)/regress

bench: $(STAMP)  ## all benchmarks, or only some: make bench BENCH="bench_cli bench_road"
	MPLBACKEND=Agg $(PY) -m benchmarks $(BENCH)

clean:
	rm -rf $(OUT) .pytest_cache build *.egg-info

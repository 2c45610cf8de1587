# Two commands do all set-up on a fresh machine with Python 3.11+:
#   make run   - create .venv if missing, install, run the shipped default trial
#   make test  - create .venv if missing, install, run the whole test suite
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: run test bench clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[all,test]'
	@touch $(STAMP)

run: $(STAMP)
	$(PY) main.py run

# two pytest workers (pytest-xdist), a file's tests on one worker so module fixtures
# run once (--dist loadgroup, tests dealt out alone, took 15.5 min against 9.7 on a
# fresh clone and let pygame state of one file reach another's tests: README, Testing);
# files in tests/conftest.py's order, longest first (xdist would order them by test count)
test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadfile --no-loadscope-reorder

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]'
	$(PY) -m benchmarks

clean:
	rm -rf $(VENV) *.egg-info

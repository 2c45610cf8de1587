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

# two pytest workers (pytest-xdist); a file with module fixtures stays on one worker
# (tests/conftest.py), every other test is dealt out alone (README, Testing)
test: $(STAMP)
	$(PY) -m pytest -q -n 2 --dist loadgroup

bench: $(STAMP)
	$(PY) -m pip install --quiet -e '.[bench]'
	$(PY) -m benchmarks

clean:
	rm -rf $(VENV) *.egg-info

# Two commands on a fresh machine: `make demo` and `make test`. Each sets itself up.
VENV ?= .venv
STAMP := $(VENV)/.bootstrapped

.PHONY: demo test lint setup
setup: $(STAMP)
$(STAMP): pyproject.toml scripts/bootstrap.sh scripts/constraints.txt
	VENV=$(VENV) bash scripts/bootstrap.sh

demo: $(STAMP)
	$(VENV)/bin/panosuncg demo

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadfile

lint: $(STAMP)
	$(VENV)/bin/ruff check panosuncg tests bench

# Two commands do everything on a fresh machine: `make demo` and `make test`.
# Both create .venv on first use (torch is pinned to 2.13.0, the CPU build).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-install

.PHONY: demo test bench install clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q "torch==2.13.0"
	$(BIN)/python -m pip install -q -e ".[dev]"
	if [ -d docs/examples/bayesarb-backoff ]; then $(BIN)/python -m pip install -q -e docs/examples/bayesarb-backoff; fi
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/bayesarb compare scenarios/paper.yaml --trials 60 --out results/paper
	$(BIN)/bayesarb plot results/paper

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) results build *.egg-info

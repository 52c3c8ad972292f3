# Two commands do everything on a fresh machine: `make demo` and `make test`.
# Both create .venv on first use (torch is pinned to 2.13.0, the CPU build).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stamp-install

.PHONY: demo test bench install clean browser-deps

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q "torch==2.13.0"
	$(BIN)/python -m pip install -q -e ".[dev,browser]"
	# setuptools' editable install finds the two package roots with an import hook, which
	# type checkers cannot follow; a plain path file lets mypy resolve bayesarb's types too
	$(BIN)/python -c 'import pathlib, sysconfig; pathlib.Path(sysconfig.get_paths()["purelib"], "bayesarb-typing.pth").write_text("".join(str(pathlib.Path(d).resolve()) + "\n" for d in ("framework", "plugins")))'
	if [ -d docs/examples/bayesarb-backoff ]; then $(BIN)/python -m pip install -q -e docs/examples/bayesarb-backoff; fi
	touch $(STAMP)

install: $(STAMP)

# The paper's experiment: 60 trials per arm on scenarios/paper.yaml, its table and its
# figures (Figure 5 from the two same-direction cases, 10 trials each).
demo: $(STAMP)
	$(BIN)/bayesarb compare scenarios/paper.yaml --trials 60 --out results/paper
	$(BIN)/bayesarb compare scenarios/same_direction_left.yaml --trials 10 --no-progress --out results/same_direction_left > /dev/null
	$(BIN)/bayesarb compare scenarios/same_direction_right.yaml --trials 10 --no-progress --out results/same_direction_right > /dev/null
	$(BIN)/bayesarb plot results/paper --same-direction results/same_direction_left results/same_direction_right

test: $(STAMP) browser-deps
	$(BIN)/python -m pytest -q

# Headless Chromium for the replay page's browser tests (Debian's chromium and
# chromium-driver), installed only where they are missing and apt-get can; elsewhere those
# tests skip with the reason (under CI=true they fail instead).
browser-deps:
	@if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		echo "installing chromium and chromium-driver for the browser tests"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null; \
	else echo "note: no chromium/chromedriver here and apt-get cannot install them: the browser tests will skip"; fi

bench: $(STAMP)
	for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) results build *.egg-info

# sinewy: `make demo`, `make test`, `make bench` do all set-up from python3 alone.
PY ?= python3
UV_VERSION := 0.13.13
TOOLS := build/tools
UV := $(TOOLS)/bin/uv
VENV := .venv
export UV_PYTHON := $(shell command -v $(PY))
export UV_PYTHON_DOWNLOADS := never
export UV_PROJECT_ENVIRONMENT := $(VENV)

.PHONY: venv demo test lint bench clean

$(UV):
	$(PY) -m venv $(TOOLS)
	$(TOOLS)/bin/pip install -q uv==$(UV_VERSION)

$(VENV)/.synced: $(UV) uv.lock pyproject.toml packages/*/pyproject.toml
	$(UV) sync --frozen --all-packages
	touch $@

venv: $(VENV)/.synced

demo: venv
	$(VENV)/bin/sinewy run examples/hello_ecs.py --headless --frames 120
	mkdir -p build
	$(VENV)/bin/sinewy run examples/orbit.py --headless --frames 120 --record build/orbit.gif
	@echo "demo: wrote build/orbit.gif (120 frames of the orbit scene, rendered headless)"

lint: venv
	$(VENV)/bin/ruff check .

test: venv lint
	bash scripts/ensure-system-deps
	$(VENV)/bin/python -m pytest

bench: venv
	mkdir -p build/bench
	for b in bench/bench_*.py; do $(VENV)/bin/python $$b || exit 1; done
	$(VENV)/bin/python bench/report.py

clean:
	rm -rf $(VENV) build

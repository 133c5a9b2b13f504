# sinewy: `make demo`, `make test`, `make bench` do all set-up from python3 alone.
PY ?= python3
UV_VERSION := 0.13.13
TOOLS := build/tools
UV := $(TOOLS)/bin/uv
VENV := .venv
export UV_PYTHON := $(shell command -v $(PY))
export UV_PYTHON_DOWNLOADS := never
export UV_PROJECT_ENVIRONMENT := $(VENV)

.PHONY: venv demo test lint bench dist docs clean

$(UV):
	$(PY) -m venv $(TOOLS)
	$(TOOLS)/bin/pip install -q uv==$(UV_VERSION)

$(VENV)/.synced: $(UV) uv.lock pyproject.toml packages/*/pyproject.toml
	$(UV) sync --frozen --all-packages
	touch $@

venv: $(VENV)/.synced

# The demo runs in a venv of its own with what a user installs: the workspace without its dev
# group (no test tools, no test-only plugin adding options or commands to `sinewy`).
DEMO := build/demo
DEMO_VENV := $(DEMO)/venv
DEMO_FRAMES := 1800
# The demo's hi-score is its own, in the build folder: a fresh demo starts from 0.
DEMO_INVADERS = INVADERS_HISCORE=$(DEMO)/invaders-hiscore.json $(DEMO_VENV)/bin/sinewy run games/invaders
DEMO_GEARS = $(DEMO_VENV)/bin/sinewy run games/gears
DEMO_GEARS_FRAMES := 900
# The character GIFs are converted from the shared test data (present beside the project).
CHARACTER := ../shared/assets/fbx/ufbx/maya_kenney_character_7700_binary.fbx
HAS_DISPLAY := from sinewy.render.context import display_available as d; raise SystemExit(not d())

$(DEMO_VENV)/.synced: $(UV) uv.lock pyproject.toml packages/*/pyproject.toml
	UV_PROJECT_ENVIRONMENT=$(DEMO_VENV) $(UV) sync --frozen --all-packages --no-dev
	touch $@

demo: $(DEMO_VENV)/.synced
	@mkdir -p $(DEMO)
	@if $(DEMO_VENV)/bin/python -c "$(HAS_DISPLAY)"; then \
	  echo "demo: opening sinewy invaders in a window (arrows or A/D move, space fires)"; \
	  $(DEMO_INVADERS); \
	else \
	  echo "demo: no display: the computer player plays $(DEMO_FRAMES) frames headless"; \
	  $(DEMO_INVADERS) --headless --frames $(DEMO_FRAMES) \
	    --size 224x256 --record $(DEMO)/invaders.gif && \
	  echo "demo: wrote $(DEMO)/invaders.gif"; \
	fi
	@if $(DEMO_VENV)/bin/python -c "$(HAS_DISPLAY)"; then \
	  echo "demo: opening sinewy gears in a window (WASD or arrows, space jumps, F punches," \
	    "the mouse looks)"; \
	  $(DEMO_GEARS); \
	else \
	  echo "demo: no display: the computer player plays sinewy gears $(DEMO_GEARS_FRAMES)" \
	    "frames headless"; \
	  $(DEMO_GEARS) --headless --frames $(DEMO_GEARS_FRAMES) --size 320x240 \
	    --record $(DEMO)/gears.gif && \
	  echo "demo: wrote $(DEMO)/gears.gif"; \
	fi
	@if [ -f $(CHARACTER) ] && $(DEMO_VENV)/bin/python -c "import sinewy.anim.viewer" 2>/dev/null; \
	then \
	  $(DEMO_VENV)/bin/sinewy view $(CHARACTER) --cycle 1.5 --crossfade 0.4 --frames 360 \
	    --size 320x240 --record $(DEMO)/character.gif && \
	  $(DEMO_VENV)/bin/sinewy view $(CHARACTER) --crowd 36 --frames 150 --size 480x270 \
	    --record $(DEMO)/crowd.gif && \
	  echo "demo: wrote $(DEMO)/character.gif (the Kenney character crossfading between its" \
	    "clips) and $(DEMO)/crowd.gif (36 of them, each at its own clip time)"; \
	else \
	  echo "demo: no character GIFs: $(CHARACTER) or the animation plugin is missing"; \
	fi

lint: venv
	$(VENV)/bin/ruff check .
	$(VENV)/bin/python scripts/typecheck.py

test: venv lint
	bash scripts/ensure-system-deps
	$(VENV)/bin/python -m pytest

bench: venv
	mkdir -p build/bench
	@[ -d build/bench/arcade/arcade ] || $(TOOLS)/bin/pip install -q --target build/bench/arcade \
	  arcade || echo "bench: arcade could not be installed: no fonts.update.10k.arcade row"
	for b in bench/bench_*.py; do $(VENV)/bin/python $$b || exit 1; done
	$(VENV)/bin/python bench/report.py

# Wheels and sdists of every distribution (the engine's and each plugin's), as PyPI users get them.
DIST := build/dist
dist: $(UV)
	$(UV) build --all-packages -q -o $(DIST)

# The docs site (mkdocs-material), warnings as errors; `make test` builds it too (tests/test_docs.py).
docs: venv
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

clean:
	rm -rf $(VENV) build

# Two entry points (README): `make run` and `make test`. Both bootstrap .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# Debian packages the tests need: the Cortex-M3 toolchain, QEMU, clang (libFuzzer), chromium,
# bossac (the Due's flasher), node and npm (`make lint`'s tsc and eslint).
DEBIAN_PACKAGES := g++ make gcc-arm-none-eabi libnewlib-arm-none-eabi \
	libstdc++-arm-none-eabi-newlib qemu-system-arm clang chromium bossa-cli nodejs npm
SUDO := $(if $(filter 0,$(shell id -u)),,sudo)

.PHONY: run test check test-repeat test-stress lint format bench soak screenshots clean \
	system-deps firmware-builds lock guide

PYTEST := $(BIN)/python -m pytest
# The quick tier (`make check`): every test that is none of these (README, 'Tests').
QUICK := not (browser or firmware or slow or soak or scene or timing)
# The whole gate in parallel: two workers on the reference machine's two cores. A
# module's tests that share its server, browser or emulator stay on one worker
# (xdist_group, tests/conftest.py), so they start once.
WORKERS ?= 2

# The exact versions (with their hashes) from the lock, then the project itself on top,
# built by the lock's setuptools (no isolated build fetching the newest).
LOCK := requirements/lock.txt
$(STAMP): pyproject.toml $(LOCK)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --require-hashes -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e '.[dev]'
	touch $(STAMP)

# The lock again from pyproject.toml's ranges (newest versions within them; uv, for
# hashes of every platform's wheels in one universal file). Then `make test`.
lock: $(STAMP)
	$(BIN)/uv pip compile pyproject.toml --extra dev --universal --generate-hashes \
		--python-version 3.11 --quiet -o $(LOCK)

# A clone keeps its database in data/ (installed, the tool keeps it in the user's data folder).
run: $(STAMP) guide
	OCS_DATABASE_URL="$${OCS_DATABASE_URL:-sqlite:///data/ocs-bench.sqlite3}" $(BIN)/ocsbench serve

# (a package counts as there when its command is: NodeSource's nodejs brings npm, and
# Debian's npm would not install beside it)
system-deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do \
		dpkg -s $$p >/dev/null 2>&1 || command -v $$p >/dev/null 2>&1 || \
			missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
		echo "installing Debian packages:$$missing"; \
		$(SUDO) apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; fi

# The firmware the tests run, built once before tests in parallel run it. PYTHON: the
# venv's, which generates the firmware's header again when device/spec.py changed (not
# a PYTHON given to this make, which only makes the venv).
FIRMWARE_MAKE = $(MAKE) --no-print-directory -C device/firmware PYTHON=$(abspath $(BIN)/python)
firmware-builds:
	$(FIRMWARE_MAKE) host qemu guards

test: system-deps $(STAMP) lint firmware-builds guide
	$(PYTEST) -n $(WORKERS) --dist loadgroup --durations=25

# Within 90 s: the linters and the quick tier, for every change.
check: $(STAMP)
	@start=$$(date +%s); \
	$(MAKE) --no-print-directory lint && \
	$(FIRMWARE_MAKE) host && \
	$(PYTEST) -n $(WORKERS) --dist loadgroup -q -m "$(QUICK)" --durations=10; \
	status=$$?; echo "make check: $$(( $$(date +%s) - start )) s"; exit $$status

# The browser and device tiers, and every timing-sensitive test, three times in a row:
# any failure fails it (a flaky test is a failing test).
test-repeat: system-deps $(STAMP) firmware-builds
	for i in 1 2 3; do echo "== run $$i of 3"; \
		$(PYTEST) -n $(WORKERS) --dist loadgroup -q tests/static tests/device && \
		$(PYTEST) -n $(WORKERS) --dist loadgroup -q -m timing tests/app tests/sim \
			|| exit 1; done

# The timing-sensitive tests beside a CPU hog on both cores, five runs: their margins
# hold on a busy machine (Debian's stress-ng).
test-stress: system-deps $(STAMP) firmware-builds
	command -v stress-ng >/dev/null || { $(SUDO) apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq stress-ng; }
	stress-ng --cpu 2 --timeout 3600 --quiet & hog=$$!; trap 'kill $$hog' EXIT; \
	for i in 1 2 3 4 5; do echo "== run $$i of 5, beside stress-ng --cpu 2"; \
		$(PYTEST) -q -m timing || exit 1; done

# The manual (docs/, mkdocs.yml) into app/guide/, which `ocsbench serve` serves at /guide/;
# strict: a broken link or anchor fails it.
# (the folders too: a page deleted changes its folder)
GUIDE_SOURCES := mkdocs.yml $(shell find docs)
app/guide/index.html: $(STAMP) $(GUIDE_SOURCES)
	$(BIN)/python -m app.manual build
guide: app/guide/index.html

# The dashboard's JS checkers at the exact versions of package-lock.json, in node_modules/.
NPM_STAMP := node_modules/.installed
$(NPM_STAMP): package.json package-lock.json
	@command -v npm >/dev/null 2>&1 || { echo "npm is missing: make system-deps (Debian's nodejs and npm)"; exit 1; }
	npm ci --ignore-scripts --no-audit --no-fund --loglevel=error
	touch $(NPM_STAMP)

# ruff on the Python; mypy on its types (pyproject.toml's [tool.mypy]: ~15 s cold, under
# a second from .mypy_cache); tsc on the dashboard's JSDoc types (tsconfig.json: strict but
# implicit any, tsconfig.strict.json: all of strict for api.js); eslint on app/static/js.
lint: $(STAMP) $(NPM_STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy
	node_modules/.bin/tsc -p tsconfig.json --noEmit
	node_modules/.bin/tsc -p tsconfig.strict.json --noEmit
	node_modules/.bin/eslint app/static/js

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

bench: $(STAMP)
	$(BIN)/ocsbench bench

# The README's dashboard screenshots, from a real server in chromium (docs/screenshots/).
screenshots: system-deps $(STAMP)
	$(BIN)/python -m tests.static.readme_screenshots docs/screenshots

# The load test (README 'Soak'): ~2 minutes, not part of `make test`. OCS_SOAK_S=60.
soak: system-deps $(STAMP)
	$(BIN)/python -m pytest -m soak -s tests/soak

clean:
	rm -rf $(VENV) build *.egg-info node_modules

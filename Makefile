# Two entry points (README): `make run` and `make test`. Both bootstrap .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# Debian packages the tests need: the Cortex-M3 toolchain, QEMU, clang (libFuzzer), chromium.
DEBIAN_PACKAGES := g++ make gcc-arm-none-eabi libnewlib-arm-none-eabi \
	libstdc++-arm-none-eabi-newlib qemu-system-arm clang chromium
SUDO := $(if $(filter 0,$(shell id -u)),,sudo)

.PHONY: run test lint format bench soak screenshots clean system-deps

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/ocsbench serve

system-deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do \
		dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
		echo "installing Debian packages:$$missing"; \
		$(SUDO) apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; fi

test: system-deps $(STAMP) lint
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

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
	rm -rf $(VENV) build *.egg-info

# dsloc: `make run` runs the main job on the simulated lab, `make test` runs the tests.
# Both first install the Debian packages the build needs, if any is missing.

SHELL := /bin/bash
CARGO ?= cargo
APT_PACKAGES := libopencv-dev clang libclang-dev libudev-dev pkg-config
OUT ?= out

.PHONY: all deps build run test lint fmt bench clean

all: build

# Install only what is absent, and say so; needs root or sudo.
deps:
	@missing=""; \
	for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "dsloc: installing missing system packages:$$missing"; \
	  if [ "$$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi; \
	  $$sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq $$missing \
	    || { echo "dsloc: could not install$$missing; install them with apt-get and retry" >&2; exit 1; }; \
	fi
	@command -v $(CARGO) >/dev/null || { echo "dsloc: cargo not found; install Rust with rustup" >&2; exit 1; }

build: deps
	$(CARGO) build --release

# The main job. At this stage: render the simulated lab along a few poses of a route.
run: build
	./target/release/dsloc check-config --config config/dsloc.toml
	./target/release/dsloc sim render --config config/dsloc.toml --pose 0,0,0 --out $(OUT)/render/start
	./target/release/dsloc sim render --config config/dsloc.toml --pose 600,0,25 --out $(OUT)/render/step
	@echo "dsloc: renders written under $(OUT)/render/"

test: deps
	$(CARGO) test --workspace

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

fmt:
	$(CARGO) fmt --all

bench: deps
	$(CARGO) bench -p dsloc-hal --bench render

clean:
	$(CARGO) clean
	rm -rf $(OUT)

# dsloc: `make run` runs the main job on the simulated lab, `make test` runs the tests.
# Both first install the Debian packages the build needs, if any is missing.

SHELL := /bin/bash
CARGO ?= cargo
APT_PACKAGES := libopencv-dev clang libclang-dev libudev-dev pkg-config fonts-dejavu-core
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

# Poses of the lab route (config/worlds/lab.toml): Z,Y,THETA in mm, mm, degrees.
ROUTE_POSES := 0,0,0 700,0,0 1200,0,60 1200,600,90 1200,1000,180 500,1000,180 0,1000,270

# The main job. At this stage: check the configuration, render the simulated lab at the poses
# of its route (laser frame, stereo pair, top view per pose), then drive the route and run the
# laser path after every move.
run: build
	./target/release/dsloc check-config --config config/dsloc.toml
	@i=0; for pose in $(ROUTE_POSES); do \
	  ./target/release/dsloc sim render --config config/dsloc.toml --pose $$pose \
	    --out $(OUT)/render/pose$$i || exit 1; i=$$((i+1)); \
	done
	@echo "dsloc: renders written under $(OUT)/render/"
	./target/release/dsloc sim route --config config/sim-fitted.toml --speedup 10 --maps $(OUT)/maps

test: deps
	$(CARGO) test --workspace

lint: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

fmt:
	$(CARGO) fmt --all

bench: deps
	$(CARGO) bench -p dsloc-hal --bench render
	$(CARGO) bench --bench laser_extract --bench tricp --bench vision --bench fusion

clean:
	$(CARGO) clean
	rm -rf $(OUT)

# kdfem — the two set-up commands on a fresh machine are `make demo` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo
OUT ?= out

.PHONY: demo test deps ccx lint bench golden fuzz validate clean

# Debian packages the test suite needs: ccx (CalculiX 2.20) for the solver cross-checks,
# the ccx test decks for the parser robustness corpus. Installed only when root and missing.
deps:
	@if ! command -v ccx >/dev/null 2>&1 || [ ! -d /usr/share/doc/calculix-ccx-test/examples ]; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    (apt-get update -qq || true) && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq calculix-ccx calculix-ccx-test >/dev/null; \
	  else echo "note: not root; install calculix-ccx and calculix-ccx-test to run the ccx tests"; fi; \
	fi

demo:
	$(CARGO) run --release --quiet -- demo

test: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets --quiet -- -D warnings
	$(CARGO) test --release

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings

bench:
	$(CARGO) bench --bench inp_throughput

# Regenerate the golden files deliberately; review the diff before committing.
golden:
	KDFEM_UPDATE_GOLDEN=1 $(CARGO) test --release --test golden

clean:
	$(CARGO) clean
	rm -rf $(OUT)

# kdfem — the two set-up commands on a fresh machine are `make demo` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo
OUT ?= out

.PHONY: demo test test-ccx test-all deps ccx lint bench golden fuzz validate clean

# Debian packages the test suite needs: ccx (CalculiX 2.20) for the solver cross-checks, the ccx
# test decks for the parser robustness corpus, gfortran for the UANISOHYPER template check.
# slurmctld, slurmd, the client and munge for the sweep test's one-node SLURM cluster (tests/slurm/).
# Installed only when root and missing.
APT_PACKAGES := calculix-ccx calculix-ccx-test gfortran slurmctld slurmd slurm-client munge
deps:
	@if ! command -v ccx >/dev/null 2>&1 || ! command -v gfortran >/dev/null 2>&1 || [ ! -d /usr/share/doc/calculix-ccx-test/examples ] \
	  || ! command -v slurmctld >/dev/null 2>&1 || ! command -v slurmd >/dev/null 2>&1 || ! command -v sbatch >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = "0" ]; then \
	    (apt-get update -qq || true) && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(APT_PACKAGES) >/dev/null; \
	  else echo "note: not root; install $(APT_PACKAGES) to run every test"; fi; \
	fi

demo:
	$(CARGO) run --release --quiet -- demo

# Fast tier: formatting and every test except the CalculiX cross-checks (clippy is `make lint`, which CI runs).
# The unit tests and the integration binary only: the examples and benchmarks hold no tests, and `make lint`
# (clippy --all-targets) compiles them.
test: deps
	$(CARGO) fmt --all -- --check
	$(CARGO) test --release --lib --test it

# The tests the fast tier leaves out (CalculiX cross-checks); the full tier is both.
test-ccx: deps
	$(CARGO) test --release --test it -- --ignored

test-all: lint test test-ccx

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --all-targets -- -D warnings

bench:
	$(CARGO) bench

# Comparisons with published figures (value, target, difference); non-zero exit when one is off.
validate:
	$(CARGO) run --release --quiet --example validate

# Short fuzzing runs of every parser (cargo-fuzz on stable via RUSTC_BOOTSTRAP).
FUZZ_SECONDS ?= 60
fuzz:
	command -v cargo-fuzz >/dev/null 2>&1 || $(CARGO) install cargo-fuzz --locked
	cd fuzz && for t in inp_parse check_deck study_parse; do RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run --fuzz-dir . $$t -- -max_total_time=$(FUZZ_SECONDS) || exit 1; done
	cd fuzz-msd && for t in msd_anybody msd_opensim msd_csv; do RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run --fuzz-dir . $$t -- -max_total_time=$(FUZZ_SECONDS) || exit 1; done

# Regenerate the golden files deliberately; review the diff before committing.
golden:
	KDFEM_UPDATE_GOLDEN=1 $(CARGO) test --release --test it -- translate::golden

clean:
	$(CARGO) clean
	rm -rf $(OUT)

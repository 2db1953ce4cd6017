# pnsa: every target that needs Python depends on `install`, so each is one command on a fresh machine.
VENV    ?= .venv
PYTHON  ?= python3
PY      := $(VENV)/bin/python
PNSA    := $(VENV)/bin/pnsa
STAMP   := $(VENV)/.installed
OUT     ?= runs

.PHONY: install test test-fast fuzz reproduce-paper examples bench lint schema chromium browser screenshots clean

install: $(STAMP)

# Re-installs only when the project metadata or the pinned versions change.
$(STAMP): pyproject.toml constraints.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test]"
	@touch $(STAMP)

# PYTHONDONTWRITEBYTECODE (set in some containers) also stops pytest caching its rewritten test modules and
# every subprocess the tests start from reusing pnsa_cli's bytecode: the tests write both (gitignored).
test: install
	PYTHONDONTWRITEBYTECODE= $(PY) -m pytest -n 2 -q

# The fast tier: numerics against their checks, spec, store, stages on tiny specs (tests/conftest.py says
# what counts as slow); under 90 s on 2 cores. `make test` runs both tiers.
test-fast: install
	PYTHONDONTWRITEBYTECODE= $(PY) -m pytest -n 2 -q -m "not slow"

# Generated designs in the hundreds (tests/generated, issue 22): FUZZ_EXAMPLES designs of up to 7 joints through every
# stage combination and a tenth as many again with figures; prints how many ran and how long they took, and the
# distinct failures with a kept design of each (FUZZ_SHRINK=1: stop at the first failure and shrink it to a minimal
# design instead). `make test` runs the fast tier (a few dozen small designs) only.
FUZZ_EXAMPLES ?= 200
fuzz: install
	@start=$$(date +%s); PYTHONDONTWRITEBYTECODE= PNSA_FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) PNSA_FUZZ_SHRINK=$(FUZZ_SHRINK) $(PY) -m pytest -q \
	  tests/generated -m fuzz; status=$$?; echo "make fuzz: FUZZ_EXAMPLES=$(FUZZ_EXAMPLES), $$(( $$(date +%s) - start )) s"; exit $$status

reproduce-paper: install
	$(PNSA) reproduce specs/paper --out $(OUT)

# The designs that are not the papers': your own robot, your own task (specs/examples/*.yaml).
examples: install
	@for s in specs/examples/*.yaml; do echo "== $$s"; $(PNSA) run $$s --out $(OUT) -q || exit 1; done

# The benchmarks also need the optional `bench` extra (CasADi, the co-design peer); the package itself never imports it.
bench: install
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,bench]"
	@mkdir -p bench/results
	@for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

lint: install
	$(VENV)/bin/ruff check pnsa_cli tests bench
	$(VENV)/bin/lint-imports

schema: install
	$(PNSA) schema > specs/schema.json

# Debian's chromium for the real-browser test (tests/report/test_browser.py), non-interactively; where it
# cannot be installed (no apt-get, no root or sudo, no network) the test is skipped and says why.
chromium:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then SUDO=""; elif command -v sudo >/dev/null 2>&1; then SUDO="sudo -n"; else SUDO=none; fi; \
	  if [ "$$SUDO" != none ] && command -v apt-get >/dev/null 2>&1; then \
	    $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1 || \
	    { $$SUDO apt-get update -q >/dev/null 2>&1 && \
	      $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1; } || true; \
	  fi; \
	  command -v chromium >/dev/null 2>&1 || echo "chromium could not be installed here: tests/report/test_browser.py will be skipped"; }

browser: install chromium
	$(PY) -m pytest -q tests/report/test_browser.py

# The README's screenshots (docs/report*.png, docs/diff*.png) from the paper spec's runs in $(OUT)/.
screenshots: install chromium
	$(PY) -m tests.report.screenshots --out $(OUT)

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache

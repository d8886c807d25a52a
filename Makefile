# ssmcheck — set-up and checks. Two commands on a fresh machine: `make demo`, `make test`.
PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test

.PHONY: demo test lint venv install install-test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# After installing, compile the engine's numba kernel once (cached beside the sources), so a
# user's first verify does not pay the ~15 s compile; and the package's bytecode, which an
# editable install does not write (with PYTHONDONTWRITEBYTECODE set, every process would
# compile the sources again: ~0.3 s of each verify's start-up, docs/performance.md).
WARM := $(BIN)/python -m compileall -q ssmcheck && \
	$(BIN)/python -c "from ssmcheck.criterion import _kernel; print('engine kernel:', _kernel.active_kernel())"

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	$(WARM)
	touch $@

$(TSTAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[test]'
	$(WARM)
	touch $@ $(STAMP)

venv install: $(STAMP)
install-test: $(TSTAMP)

demo: $(STAMP)
	@mkdir -p demo_out
	$(BIN)/ssmcheck limits --region upper_arm --mass 14 --stopping-time 0.5 --plot demo_out/fig1.png
	$(BIN)/ssmcheck verify sample_logs/handover_mixed.mcap --config sample_logs/handover_mixed.toml \
		--json demo_out/verdict.json --cycles demo_out/cycles.csv --report demo_out/report \
		--rrd demo_out/recording.rrd; status=$$?; \
		echo "verify exit status: $$status (0 = compliant; see demo_out/report/index.html)"; \
		test $$status -eq 0

test: $(TSTAMP)
	$(BIN)/python -m pytest -q

# Static checks (CI runs them before the tests): ruff lint + format check, mypy on the package.
lint: $(TSTAMP)
	$(BIN)/ruff check ssmcheck tests benchmarks
	$(BIN)/ruff format --check ssmcheck tests benchmarks
	$(BIN)/mypy ssmcheck

bench: $(TSTAMP)
	$(BIN)/pip install --quiet -e '.[test,bench]'
	$(BIN)/python benchmarks/bench_engine.py --quick
	$(BIN)/python benchmarks/bench_verify.py --duration 20 --jobs 1 2 --rrd --memory-scaling

clean:
	rm -rf $(VENV) demo_out .pytest_cache .hypothesis

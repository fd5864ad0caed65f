# The same commands CI runs. A new user needs only the README's two commands.
PY ?= python3
export RAYON_NUM_THREADS ?= 2

.PHONY: dev install test test-rust test-python bench validate docs clean

install:            ## build the Rust core and install the package (+ test extras)
	$(PY) -m pip install -e ".[test]"

dev: install

test: test-rust test-python   ## the whole suite (what .ci/run calls)

test-rust:
	cargo test --release -p mesosph-core

test-python:
	$(PY) -m pytest -q python/tests

bench:              ## criterion benches + the whole-run block benchmark (with PySPH side by side)
	cargo bench -p mesosph-core -- --warm-up-time 1 --measurement-time 5
	mesosph bench block --threads 1 2 --peer ../shared/peer/run.sh --out runs/bench.json

validate:           ## long validations against reference data (minutes to hours)
	mesosph validate-case column --out runs/validation
	mesosph validate-case collapse --out runs/validation

clean:
	rm -rf target runs

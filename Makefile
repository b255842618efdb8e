# tethersim: the two commands a newcomer types are `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEMO_SCENARIO := examples/demo.toml
OUT := out

.PHONY: demo test venv generate check-generated lint-imports bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

venv: $(STAMP)

## Run the bundled demo scenario: result file, figures and a summary under out/.
demo: $(STAMP)
	mkdir -p $(OUT)
	$(BIN)/tethersim run $(DEMO_SCENARIO) -o $(OUT)/demo.nc --csv $(OUT)/demo.csv --plots $(OUT)/figures

## Run the test suite, the generated-code staleness check and the layer contract.
test: $(STAMP)
	$(BIN)/python -m tethersim.symbolic.codegen --check
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

## Regenerate src/tethersim/model/_generated.py from the Lagrangian.
generate: $(STAMP)
	$(BIN)/python -m tethersim.symbolic.codegen

bench: $(STAMP)
	$(BIN)/python benchmarks/single_run.py

clean:
	rm -rf $(OUT) .pytest_cache

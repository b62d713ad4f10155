# bogie-cosim: the two set-up commands are `make demo` (main job) and `make test` (tests).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
# the demo needs the package and its run-time dependencies only; tests and lint add the extras
DEMO_STAMP := $(VENV)/.demo-stamp
FMUS   := fmus/DriveUnit.fmu fmus/WheelRail.fmu fmus/BogieFrame.fmu fmus/CarBody.fmu
SOURCES := $(shell find src orchestrator -name '*.py' -o -name '*.c' -o -name '*.h' -o -path '*_fmu/doc/*' 2>/dev/null)

.PHONY: demo test test-slow lint bench fmus clean reproduce reproduce-quick

$(DEMO_STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	touch $(DEMO_STAMP)

$(STAMP): $(DEMO_STAMP)
	$(BIN)/python -m pip install --quiet -e ".[test,dev]"
	touch $(STAMP)

$(FMUS) &: $(DEMO_STAMP) $(SOURCES)
	$(BIN)/bogie-cosim build --out fmus

## The package's bytecode, compiled once: a command then starts without compiling its modules, also
## where the environment forbids writing bytecode (PYTHONDONTWRITEBYTECODE), about 0.2 s per start.
BYTECODE := $(VENV)/.bytecode-stamp
$(BYTECODE): $(DEMO_STAMP) $(SOURCES)
	$(BIN)/python -m compileall -q src orchestrator > /dev/null
	touch $(BYTECODE)

fmus: $(FMUS) $(BYTECODE)

## The paper's six configurations (docs/model.md §6) as shipped scenarios.
PAPER_CONFIGURATIONS = config1_no_drive config2_rigid_drive config3_single_wheelset config4_flexible_fy3_xi1 \
	paper_bogie config6_flexible_fy4_xi03

## Main job: install, build the FMUs, run the paper bogie, write results and plots to runs/demo.
demo: $(FMUS) $(BYTECODE)
	$(BIN)/bogie-cosim run scenarios/paper_bogie.toml --out runs/demo
	$(BIN)/bogie-cosim stability $(PAPER_CONFIGURATIONS:%=scenarios/%.toml) > runs/demo/stability.txt && cat runs/demo/stability.txt
	$(BIN)/bogie-cosim rootlocus $(PAPER_CONFIGURATIONS:%=scenarios/%.toml) --out runs/demo

## Tests (the default, fast set; CI runs this) on TEST_WORKERS pytest-xdist workers, each test file on
## one worker (its module fixtures built once); the expensive artefacts are shared (tests/shared_cache.py).
TEST_WORKERS ?= 2
test: $(STAMP) $(FMUS) $(BYTECODE)
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

## Long studies, on demand.
test-slow: $(STAMP) $(FMUS)
	$(BIN)/python -m pytest -q -m slow -n $(TEST_WORKERS) --dist loadfile

## The paper's analysis into one report.html (quick: minutes; full: a slow job).
reproduce-quick: $(FMUS) $(BYTECODE)
	$(BIN)/bogie-cosim reproduce --quick --out runs/reproduce-quick

reproduce: $(FMUS) $(BYTECODE)
	$(BIN)/bogie-cosim reproduce --out runs/reproduce

lint: $(STAMP)
	$(BIN)/ruff check src orchestrator tests bench examples

bench: $(STAMP) $(FMUS)
	@for b in bench/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf runs fmus/*.fmu fmus/native .pytest_cache

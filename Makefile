# Autoflight workspace. Everything a fresh machine needs is installed from here.
SHELL := /bin/bash
.ONESHELL:
.SHELLFLAGS := -eu -o pipefail -c

VENV      ?= .venv
PY        := $(VENV)/bin/python
STAMP     := $(VENV)/.requirements.stamp
ACTIVATE  := set +u && source $(VENV)/bin/activate && source install/setup.bash && set -u
PYTEST_ARGS ?=
# make test: pytest-xdist, one worker per core; tests grouped and ordered by conftest.py
PYTEST_XDIST ?= -n auto --dist loadgroup

.PHONY: all venv build demo test bench clean distclean check-python paper compare dispersion sensing landing

all: build

check-python:
	@if [ ! -x "$(PY)" ]; then
	  PYBIN=""; for c in python3.11 python3.12 python3; do
	    v=$$($$c -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null) || continue;
	    if [ "$$v" = "3.11" ] || [ "$$v" = "3.12" ]; then PYBIN=$$c; break; fi;
	  done;
	  if [ -z "$$PYBIN" ]; then
	    echo "error: Python 3.11 or 3.12 is required (ROS 2 Jazzy wheels); found: $$(python3 --version 2>&1)" >&2; exit 2; fi;
	  echo "creating $(VENV) with $$PYBIN"; $$PYBIN -m venv $(VENV);
	fi
	@v=$$($(PY) -c 'import sys; print("%d.%d" % sys.version_info[:2])');
	if [ "$$v" != "3.11" ] && [ "$$v" != "3.12" ]; then
	  echo "error: $(VENV) uses Python $$v; Python 3.11 or 3.12 is required (remove $(VENV) and retry)" >&2; exit 2; fi

$(STAMP): requirements.txt constraints.txt | check-python
	$(PY) -m pip install --disable-pip-version-check -q -r requirements.txt -c constraints.txt
	touch $(STAMP)

venv: check-python $(STAMP)

build: venv
	@set +u; source $(VENV)/bin/activate; set -u
	export AMENT_PREFIX_PATH="$$(cd $(VENV) && pwd)$${AMENT_PREFIX_PATH:+:$$AMENT_PREFIX_PATH}"
	colcon build --base-paths src --event-handlers console_cohesion- summary- 2>&1 | { grep -v "^WARNING: Location\|byte-compiling is disabled\|local_setup\|^---\|^$$" || true; }
	test -f install/setup.bash
	n=$$(colcon list --base-paths src | grep -c '(ros.ament_python)'); t=$$(colcon list --base-paths src | wc -l)
	if [ "$$n" != "$$t" ]; then echo "error: not every package is ros.ament_python:"; colcon list --base-paths src; exit 1; fi
	for p in $$(colcon list --base-paths src -n); do test -d install/$$p || { echo "error: $$p did not install"; exit 1; }; done

demo: build
	@$(ACTIVATE)
	autoflight step --axis roll --amplitude 30 --airspeed-kt 90 --duration 25 --out out/demo_roll_step
	autoflight fly src/autoflight_bringup/plans/triangle.yaml --controller ndi --out out/demo_triangle
	echo "results: out/demo_roll_step (roll step and back) and out/demo_triangle (triangle plan, ndi):"
	echo "         timeseries.csv, metrics.json, plots/"

test: build
	@$(ACTIVATE)
	ruff check src tests benchmarks
	python -m pytest $(PYTEST_XDIST) $(PYTEST_ARGS)

bench: build
	@$(ACTIVATE)
	python benchmarks/run.py

paper: build
	@$(ACTIVATE)
	python benchmarks/paper.py
	python benchmarks/sensing.py
	python benchmarks/landing.py

sensing: build  ## docs/results.md#sensors-and-navigation (ideal vs nominal sensors, sensor faults)
	@$(ACTIVATE)
	python benchmarks/sensing.py

landing: build  ## docs/results.md#takeoff-and-landing (takeoff, landing, crosswind, go-around, 20-landing dispersion)
	@$(ACTIVATE)
	python benchmarks/landing.py

compare: build  ## COMPARE_ARGS=--resume goes on after an interruption
	@$(ACTIVATE)
	python benchmarks/compare.py $(COMPARE_ARGS)

dispersion: build  ## 3000 flights (docs/results.md#dispersion); DISPERSION_ARGS=--resume goes on
	@$(ACTIVATE)
	python benchmarks/dispersion.py $(DISPERSION_ARGS)

clean:
	rm -rf build install log out

distclean: clean
	rm -rf $(VENV)

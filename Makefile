# bumpers_ros: set up, build (colcon, the ROS way), run the demo, test, benchmark, lint.
# Every target is safe to run on a fresh machine: it sets up what it needs first.
SHELL := /bin/bash
.DEFAULT_GOAL := demo

# Network rule: DDS discovery stays on loopback for every process started from here.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_DOMAIN_ID ?= $(shell echo $$(( 10 + $$$$ % 90 )))
export PYTHONUNBUFFERED := 1

PYTHON ?= python3
VENV := $(CURDIR)/.venv
PY := $(VENV)/bin/python
DEPS := $(VENV)/.stamp-deps
BENCH_DEPS := $(VENV)/.stamp-bench
BUILT := install/.stamp-build
SOURCES := $(shell find bumpers_ros config maps launch resource -type f \
             -not -path '*/__pycache__/*' 2>/dev/null) setup.py setup.cfg package.xml
# The environment of a sourced ROS workspace: the venv's ROS packages plus our install tree.
ROSENV := export AMENT_PREFIX_PATH=$(VENV) && source install/setup.bash &&

.PHONY: setup build demo test bench lint clean

setup: $(BUILT)

$(DEPS): requirements.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	touch $@

$(BUILT): $(DEPS) $(SOURCES)
	export AMENT_PREFIX_PATH=$(VENV) && source $(VENV)/bin/activate && \
	  mkdir -p log && colcon --log-base log build --merge-install --event-handlers console_cohesion- \
	  > log/colcon-build.txt 2>&1 || { cat log/colcon-build.txt; exit 1; }
	touch $@

build: $(BUILT)

# The main job: the closed-loop demo on the default map: bringup (all five nodes, headless),
# `navigate --to lab`, progress on the terminal; result.json, summary.txt and run.png go to
# $(DEMO_OUT). Exit status 0 only when the robot arrived.
DEMO_OUT ?= results/demo
demo: $(BUILT)
	$(ROSENV) install/lib/bumpers_ros/navigate --to lab --map second_left.yaml --launch \
	  --real-time-factor 10 --out $(DEMO_OUT) $(ARGS)

# The whole test suite (unit, node-level over DDS, closed-loop).
test: $(BUILT)
	$(ROSENV) $(PY) -m pytest test $(PYTEST_ARGS)

$(BENCH_DEPS): requirements-bench.txt $(DEPS)
	$(PY) -m pip install --quiet -r requirements-bench.txt
	touch $@

# Benchmarks: speed and quality figures (not part of the test suite).
# BENCH=sim|route|schedule runs one; by default every test/benchmarks/bench_*.py runs in turn.
BENCH ?= *
bench: $(BUILT) $(BENCH_DEPS)
	$(ROSENV) for f in test/benchmarks/bench_$(BENCH).py; do \
	  echo "== $$f"; $(PY) $$f $(ARGS) || exit 1; done

lint: $(DEPS)
	$(PY) -m flake8 bumpers_ros test launch setup.py tools

clean:
	rm -rf build install log

# Two commands on a fresh clone: `make run` (the lab experiment) and `make test`.
# Both create .venv (ROS 2 Jazzy from the PyPI wheels, every dependency pinned in
# requirements.txt) and install the package into it when missing or out of date.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Isolated discovery by default; tests reserve their own domain IDs on top of this.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST

.PHONY: run test test-quick lint bench simulate clean venv soak ros-tools test-compat \
	release-tools

venv: $(STAMP)

$(STAMP): requirements.txt setup.py setup.cfg package.xml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	$(PY) -m hydraulic_axis.model.warm
	touch $(STAMP)

# ROS 2 Jazzy's command-line and launch tools (ros2 launch/run/param/topic/service, launch_testing,
# launch_pytest, colcon-bash) into .venv where a directory of their wheels exists: they have no
# PyPI release (ROS_TOOLS/README.md). Not a dependency of the package: a Jazzy machine has them
# from its ROS installation, and the tests that need them skip where they are absent.
# ROS_TOOLS: ../shared/ros-tools beside the checkout, else /work/shared/ros-tools (this machine).
ROS_TOOLS ?= $(firstword $(wildcard ../shared/ros-tools /work/shared/ros-tools))
ROS_TOOLS_STAMP := $(VENV)/.ros-tools-installed
ROS_TOOLS_WHEELS := $(wildcard $(ROS_TOOLS)/wheels/*.whl $(ROS_TOOLS)/wheels/pytest-below-9.1/*.whl)

ifeq ($(ROS_TOOLS),)
ros-tools: $(STAMP)
	@echo "make ros-tools: no ../shared/ros-tools (set ROS_TOOLS=DIR): the tests that run" \
	     "ros2 / colcon / launch_testing will skip"
else
ros-tools: $(ROS_TOOLS_STAMP)
endif

# pytest-below-9.1/: launch_testing's pytest plugin needs pytest <= 9.0 (pinned in requirements.txt)
# (a ROS_TOOLS without wheels/: "No rule to make target 'DIR/wheels'")
$(ROS_TOOLS_STAMP): $(STAMP) requirements-ros-tools.txt $(ROS_TOOLS)/wheels $(ROS_TOOLS_WHEELS)
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps \
	    $(ROS_TOOLS)/wheels/*.whl $(ROS_TOOLS)/wheels/pytest-below-9.1/*.whl
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements-ros-tools.txt
	touch $(ROS_TOOLS_STAMP)

# `hydraulic-axis run` exits 0 or 1 with the comparison's verdict: 1 (features outside the
# measurement's tolerance) is a finding of the experiment (explained in report.md and the README),
# not a failed run. Anything else fails `make run`: 2 bad input, 3 a node failed, 70 an internal
# error (traceback in the run's logs/), 130 interrupted.
run: $(STAMP)
	@$(VENV)/bin/hydraulic-axis run $(RUN_ARGS); status=$$?; \
	case $$status in \
	  0) echo "make run: done; every feature within the measurement's tolerance";; \
	  1) echo "make run: done; some features lie outside the measurement's tolerance" \
	          "(see report.md)";; \
	  2) echo "make run: FAILED: bad input (status 2)" >&2; exit 2;; \
	  3) echo "make run: FAILED: a node failed (status 3)" >&2; exit 3;; \
	  *) echo "make run: FAILED: hydraulic-axis run exited with status $$status" >&2; \
	     exit $$status;; \
	esac

simulate: $(STAMP)
	$(VENV)/bin/hydraulic-axis simulate $(SIM_ARGS)

# with the ROS 2 tools where they are at hand (ros-tools), as CI runs it, in two phases. First
# every test not marked `exclusive`, the modules shared out to TEST_WORKERS processes
# (pytest-xdist, a module to one worker, so module fixtures are made once; each test that starts
# nodes reserves a ROS domain of its own; the kernels were compiled once, by the venv step).
# Three on two cores, because much of the suite waits (1 kHz traffic in real time, process
# start-up, discovery): doc/ros.md#tests has the figures. Then the `exclusive` tests alone, in
# one process: 1 kHz nodes in real time whose every message or wall-clock timing is judged, which a
# machine kept busy by other tests starves (pytest.ini). Both phases run; either failing fails.
# TEST_WORKERS=0: the first phase in one process too. JUNIT=PREFIX: PREFIX-{shared,exclusive}.xml
TEST_WORKERS ?= 3
test: $(STAMP) ros-tools
	status=0; \
	$(PY) -m pytest -m 'not exclusive' $(if $(filter-out 0,$(TEST_WORKERS)),-n $(TEST_WORKERS) \
	    --dist loadfile) $(if $(JUNIT),--junitxml=$(JUNIT)-shared.xml) || status=1; \
	$(PY) -m pytest -m exclusive $(if $(JUNIT),--junitxml=$(JUNIT)-exclusive.xml) || status=1; \
	exit $$status

# the edit-test loop: the modules marked `quick` (model, bags, comparison, fit units; pytest.ini)
# without their tests marked slow (a CLI in a subprocess, a fit, a reference solve)
test-quick: $(STAMP)
	$(PY) -m pytest -m 'quick and not slow'

# Ubuntu 24.04's libraries (what `rosdep install` gives a Jazzy user: numpy 1.26.4, scipy 1.11.4,
# matplotlib 3.6.3, PyYAML 6.0.1, numba 0.59.1; requirements-compat.txt) in a venv of their own,
# .venv-compat: the tests that need no DDS, then the offline commands as the README and doc/fit.md
# show them (simulate, compare, fit, sweep) into a scratch directory; compare's and fit's status 1
# is their verdict (outside the tolerance; intervals not valid: doc/fit.md's two-parameter example
# ends at its bounds, with numpy 2 as with 1.26), not a failure. numba's cache of this venv
# is its own (NUMBA_CACHE_DIR): the two numba versions must not share the source tree's cache.
COMPAT_VENV := .venv-compat
COMPAT_PY := $(COMPAT_VENV)/bin/python
COMPAT_STAMP := $(COMPAT_VENV)/.installed
COMPAT_ENV := NUMBA_CACHE_DIR=$(CURDIR)/$(COMPAT_VENV)/numba-cache
COMPAT_OUT := $(COMPAT_VENV)/commands
$(COMPAT_STAMP): requirements-compat.txt setup.py setup.cfg package.xml
	test -x $(COMPAT_PY) || $(PYTHON) -m venv $(COMPAT_VENV)
	$(COMPAT_PY) -m pip install --quiet --disable-pip-version-check -r requirements-compat.txt
	$(COMPAT_PY) -m pip install --quiet --disable-pip-version-check --no-deps \
	    --no-build-isolation -e .
	$(COMPAT_ENV) $(COMPAT_PY) -m hydraulic_axis.model.warm
	touch $(COMPAT_STAMP)

test-compat: $(COMPAT_STAMP)
	$(COMPAT_PY) -c 'import numpy, scipy, matplotlib, yaml, numba, pyarrow; \
	    print("test-compat:", *(f"{m.__name__} {m.__version__}" for m in \
	    (numpy, scipy, matplotlib, yaml, numba, pyarrow)))'
	$(COMPAT_ENV) $(COMPAT_PY) -m pytest -m '(quick or compat) and not exclusive'
	rm -rf $(COMPAT_OUT) && mkdir -p $(COMPAT_OUT)
	$(COMPAT_ENV) $(COMPAT_VENV)/bin/hydraulic-axis simulate --out $(COMPAT_OUT)/sim
	$(COMPAT_ENV) $(COMPAT_VENV)/bin/hydraulic-axis compare $(COMPAT_OUT)/sim/trace.csv \
	    --out $(COMPAT_OUT)/compare; status=$$?; test $$status -le 1
	$(COMPAT_ENV) $(COMPAT_VENV)/bin/hydraulic-axis fit --preset lab_rig \
	    --param friction.coulomb=200:0:1500 --param friction.stribeck=600:0:3000 \
	    --out $(COMPAT_OUT)/fit; status=$$?; test $$status -le 1 && \
	    test -s $(COMPAT_OUT)/fit/report.json
	$(COMPAT_ENV) $(COMPAT_VENV)/bin/hydraulic-axis sweep --method sobol --samples 64 \
	    --preset lab_rig --param friction.coulomb=200:0:1000 \
	    --param friction.stribeck=600:0:2000 --out $(COMPAT_OUT)/sweep
	test -s $(COMPAT_OUT)/sweep/table.csv && test -s $(COMPAT_OUT)/sweep/table.parquet
	@echo "make test-compat: passed on Ubuntu 24.04's library versions"

# rosdep, bloom and catkin_pkg from PyPI (requirements-release.txt) in a venv of their own, made
# once and cached in ~/.cache/hydraulic_axis (test/release_tools.py; test_rosdep.py uses it);
# prints its bin directory. doc/release.md: rosdep against ../shared/rosdistro, bloom-generate.
release-tools:
	@$(PYTHON) test/release_tools.py

# also part of `make test` (test/test_flake8.py)
lint: $(STAMP)
	$(PY) -m flake8

bench: $(STAMP)
	$(PY) bench/run_all.py

# the suite's own soak check (not part of `make test`): fresh clones of HEAD, `make test` in each,
# N quiet runs and some with one core kept busy; every failure with its test id (tools/soak.py)
SOAK_ARGS ?= -n 3 --load 1
soak:
	$(PYTHON) tools/soak.py $(SOAK_ARGS)

clean:
	rm -rf $(VENV) $(COMPAT_VENV) build install log *.egg-info

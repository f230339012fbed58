# Guided self-organization - ROS 2 Jazzy node stack.
#   make setup   venv + pinned requirements + colcon build (idempotent)
#   make test    setup if needed, then lint and the whole test suite
#   make demo    setup if needed, then the default scenario (see README)
#   make bench   benchmarks (numbers printed, nothing asserted; soak: benchmarks/soak.py)
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PYTHON ?= python3.11
VENV := .venv
WS := ros_ws
STAMP := $(VENV)/.stamp
PKGS := gso_msgs_py gso_controller gso_sim_bridge gso_experiments
BUILD_INPUTS := $(foreach p,$(PKGS),$(p)/package.xml $(p)/setup.py $(p)/setup.cfg) \
	$(wildcard gso_experiments/launch/*.yaml params/*.yaml params/robots/*.yaml gso_sim_bridge/gso_sim_bridge/models/*.xml)
ACTIVATE := source $(WS)/activate
PYTEST_ARGS ?=

.PHONY: setup test demo bench lint clean libode
setup: libode $(STAMP) $(WS)/install/.stamp $(VENV)/.ros2-stamp

# libode (ODE 0.16, LpzRobots' engine: physics ode) from the system's packages: installed
# here when missing and we may (root, apt-get); else setup goes on with MuJoCo only
libode:
	@if ! ldconfig -p | grep -q 'libode\.so\.8 '; then \
		if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
			echo "installing libode8 (physics ode)"; \
			apt-get install -y -q libode8 >/dev/null 2>&1 \
				|| { apt-get update -q >/dev/null && apt-get install -y -q libode8 >/dev/null; } \
				|| echo "make setup: could not install libode8; physics ode unavailable"; \
		else \
			echo "make setup: libode is not installed, physics ode unavailable (add it: sudo apt-get install libode8)"; \
		fi; \
	fi

$(STAMP): requirements.txt
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) on PATH"; exit 1; }
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	@# (grep drops pip's notes about this machine's missing local index folders)
	$(VENV)/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt 2>&1 \
		| { grep -v "^WARNING: Location 'file:///opt/" || true; }
	touch $@

$(WS)/install/.stamp: $(STAMP) $(BUILD_INPUTS)
	@# a file removed from the sources leaves a dangling symlink in a symlink-install
	@# build, which colcon then fails to copy: drop those first
	@if [ -d $(WS)/build ]; then find $(WS)/build $(WS)/install -xtype l -delete; fi
	$(ACTIVATE) && cd $(WS) && colcon --log-base log build --symlink-install \
		--event-handlers console_direct- --base-paths src >/dev/null
	@# compile the numba kernels once (cached): nodes must not compile in their first step
	$(ACTIVATE) && python -c "from gso_controller.homeokinesis import warm_up; warm_up(); \
		from gso_experiments.metrics import smoothed; import numpy; smoothed(numpy.ones((3, 2)), 0.01, 1.0); \
		from gso_sim_bridge.registry import make_robot; make_robot('spherical').odometry(); \
		from gso_sim_bridge import ode_lib, ode_robots; ode_lib.available() and ode_robots.warm_up(); \
		[make_robot(k).step([0.0, 0.0, 0.0][:n]) for k, n in (('spherical', 3), ('twowheeled', 2))]; \
		from gso_experiments.runner import run; from gso_experiments.scenario import load_scenario; \
		run(load_scenario('spherical_free').with_overrides(minutes=0.01), record=False)"
	touch $@

# The ros2 command-line fallback goes into the venv only where no real ros2 exists.
$(VENV)/.ros2-stamp: $(STAMP) ros_ws/ros2cli_fallback/ros2
	@if [ -n "$${ROS_DISTRO:-}" ] && command -v ros2 >/dev/null && [ "$$(command -v ros2)" != "$(CURDIR)/$(VENV)/bin/ros2" ]; then \
		echo "real ros2 found at $$(command -v ros2): fallback not installed"; \
	else \
		printf '#!%s\nimport sys\nsys.path.insert(0, "%s")\nfrom gso_ros2cli.main import main\nsys.exit(main())\n' \
			"$(CURDIR)/$(VENV)/bin/python" "$(CURDIR)/ros_ws/ros2cli_fallback" > $(VENV)/bin/ros2; \
		chmod 755 $(VENV)/bin/ros2; \
	fi
	touch $@

# where setup could install libode (CI runs as root), the ODE tests must run, not skip.
# Two workers: most of a test's time is waiting on processes and DDS (one worker kept
# ~0.8 of the 2 cores busy); tests marked solo run alone (tests/conftest.py)
test: setup
	$(ACTIVATE) && ruff check --quiet .
	$(ACTIVATE) && if [ "$$(id -u)" = 0 ]; then export GSO_REQUIRE_ODE=1; fi \
		&& python -m pytest -q tests -n 2 --dist loadgroup --no-loadscope-reorder $(PYTEST_ARGS)

demo: setup
	$(ACTIVATE) && python -m gso_experiments.demo

bench: setup
	$(ACTIVATE) && for b in benchmarks/bench_*.py; do echo "== $$b"; python $$b || exit 1; done

lint: setup
	$(ACTIVATE) && ruff check .

clean:
	rm -rf $(VENV) $(WS)/build $(WS)/install $(WS)/log

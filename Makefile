# Fresh machine: `make run` opens the app (on the simulator when no 1056 is attached);
# `make test` runs the whole suite under Xvfb so OpenGL renders for real (Mesa llvmpipe).
# Both first install the system packages this machine lacks (packaging/install-system-packages.sh,
# the lists in packaging/system-packages-*.txt; docs/fresh-machine.md), then the venv.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SYSTEM_PACKAGES := sh packaging/install-system-packages.sh

.PHONY: run test lint venv bench install-desktop clean

# A failed `python3 -m venv` (Debian/Ubuntu without python3-venv) leaves a venv without pip:
# remove it, so the next run starts again, and say what to install.
$(STAMP): pyproject.toml core/ins/kernel.py
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || { rm -rf $(VENV); \
		echo "imuscope: '$(PYTHON) -m venv $(VENV)' failed; on Debian/Ubuntu install the venv module with: sudo apt-get install python3-venv" >&2; \
		exit 1; }
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	# the INS loops compiled by numba once, here, rather than inside the first test or run
	$(PY) -c "from imuscope.core.ins.kernel import warm_up; warm_up()"
	touch $(STAMP)

venv: $(STAMP)

run:
	@$(SYSTEM_PACKAGES) run
	@$(MAKE) --no-print-directory venv
	$(VENV)/bin/imuscope

# xvfb-run gives the suite a real X server with GLX (llvmpipe); without it the GUI tests skip.
test:
	@$(SYSTEM_PACKAGES) test
	@$(MAKE) --no-print-directory venv
	@status=0; if command -v xvfb-run >/dev/null 2>&1 && [ -z "$$IMUSCOPE_NO_XVFB" ]; then \
		xvfb-run -a -s "-screen 0 1600x1000x24 +extension GLX +render -noreset" \
			$(PY) -m pytest -q -p no:cacheprovider $(PYTEST_ARGS) || status=$$?; \
	else \
		$(PY) -m pytest -q -p no:cacheprovider $(PYTEST_ARGS) || status=$$?; \
	fi; \
	if [ $$status -eq 5 ]; then echo "make test: pytest ran no test (exit 5: nothing collected for PYTEST_ARGS='$(PYTEST_ARGS)')" >&2; fi; \
	exit $$status

# pyflakes' errors, syntax errors, and the formatter's layout ([tool.ruff] in pyproject.toml)
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: $(STAMP)
	$(VENV)/bin/imuscope bench

install-desktop: $(STAMP)
	sh packaging/install-desktop.sh "$(CURDIR)"

clean:
	rm -rf $(VENV) build dist *.egg-info

# make report  — bootstrap .venv (first time), then write the report (QUALITY=draft|standard|final, default standard)
# make test    — bootstrap .venv (first time), then run the whole test suite
# make bench   — benchmarks (ratios against Mitsuba's built-ins), rewrites BENCHMARKS.md
# make clean   — remove the venv, caches and generated reports

VENV  := .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.lightgap-installed
PYTEST_ARGS ?=

.PHONY: report test bench clean venv

venv: $(STAMP)

$(STAMP): pyproject.toml tools/bootstrap.sh
	bash tools/bootstrap.sh
	touch $(STAMP)

QUALITY ?= standard

report: $(STAMP)
	$(VENV)/bin/lightgap report --quality $(QUALITY)

test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

bench: $(STAMP)
	$(PY) bench/run.py $(if $(QUICK),--quick,) $(if $(RESUME),--resume,) $(if $(ONLY),--only $(ONLY),)

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info
	find reports -mindepth 1 ! -name .gitignore ! -name README.md -exec rm -rf {} +
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

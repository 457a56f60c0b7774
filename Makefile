# tracking-zoo: `make demo` (the main job) and `make test`; each does its own set-up.
.PHONY: setup demo test clean-runs

setup:
	@bash scripts/setup_system.sh
	@bash scripts/setup_venv.sh

demo: setup
	@.venv/bin/tz sweep configs/sweep/quickstart.yaml > .demo-out.txt; status=$$?; \
	  folder=$$(tail -n 1 .demo-out.txt); rm -f .demo-out.txt; \
	  if [ $$status -ne 0 ]; then exit $$status; fi; \
	  cat "$$folder/table.md"; echo "$$folder"

test: setup
	@.venv/bin/python -m pytest -q

clean-runs:
	rm -rf runs

# Regenerate every table in docs/results.md, README.md, plugins/*/README.md and research/ from the
# command named beside it (scripts/tables.py; the commands take what they take: the executor sweep
# and the soak are an hour or more each on 2 cores, the whole run several hours). tables-check
# checks the markers and runs nothing.
.PHONY: tables tables-check
tables:
	@.venv/bin/python scripts/tables.py

tables-check:
	@.venv/bin/python scripts/tables.py --check

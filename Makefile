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

# Regenerate every table in README.md, plugins/*/README.md and docs/ from the command named beside
# it (scripts/tables.py; the commands take what they take: the executor sweep and the soak are an
# hour or more each on 2 cores, the whole run several hours).
.PHONY: tables
tables:
	@.venv/bin/python scripts/tables.py

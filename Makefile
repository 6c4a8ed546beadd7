# springwing: `make report` regenerates everything; `make test` checks it.
CARGO ?= cargo
SPRINGWING = $(CARGO) run --quiet --bin springwing --
PROFILE ?= full

.PHONY: report test bench data clean status

report:
	$(SPRINGWING) run --profile $(PROFILE)
	@echo "report: reports/out/springwing.pdf"

data:
	$(SPRINGWING) lab --profile $(PROFILE)

test:
	$(CARGO) test --workspace --no-fail-fast

bench:
	$(CARGO) bench --workspace

status:
	$(SPRINGWING) status --profile $(PROFILE)

clean:
	$(SPRINGWING) clean

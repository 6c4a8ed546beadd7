# springwing: `make report` regenerates everything; `make test` checks it.
CARGO ?= cargo
# cargo's own progress shows while the first build runs
SPRINGWING = $(CARGO) run --bin springwing --
PROFILE ?= full

.PHONY: report test bench bench-ensemble data clean status prerequisites

report:
	@echo "report: the first build compiles typst and polars (about 20 min on 2 cores); later ones take seconds"
	$(SPRINGWING) bundle --profile $(PROFILE)
	@echo "report: reports/out/springwing.pdf, its web twin reports/out/html/index.html and the supplement reports/out/supplement/"

data:
	$(SPRINGWING) lab --profile $(PROFILE)

# pdftotext and the Python MCAP reader, installed when missing
prerequisites:
	tools/prerequisites.sh

test: prerequisites
	$(CARGO) test --workspace --no-fail-fast

# The science crates' benchmarks (the pipeline crate has none; building it in
# release would add typst and polars for nothing). Each prints its numbers.
BENCH_CRATES = signal metrics simulation ingest lab phylogenetics
bench:
	$(CARGO) bench $(foreach c,$(BENCH_CRATES),-p springwing-$(c)) --benches

# seeds per minute of `springwing ensemble`, local and through SLURM with 1
# and 2 tasks at a time (tools/slurm-up.sh starts a single-node cluster)
bench-ensemble:
	tools/bench-ensemble.sh

status:
	$(SPRINGWING) status --profile $(PROFILE)

clean:
	$(SPRINGWING) clean

# Titan parafoil: SIL harness and no_std flight software.
#
#   make build          release build of the whole workspace (host)
#   make run            one SIL descent: out/$(SCENARIO).mcap and out/$(SCENARIO).json
#                       (make run SCENARIO=foo for another scenario)
#   make test           every test of the workspace (the test command of the README)
#   make test-campaigns the thesis' 500-run wind-estimation campaigns, asserted (≈ 1 h)
#   make bench          the SIL benchmarks
#   make doc            the API documentation of the workspace (target/doc), warnings refused
#   make fsw-embedded   fsw cross-built for $(EMBEDDED_TARGETS) into target/embedded
#   make fsw-size       size of fsw on those targets (sections and state struct)
#   make fsw-firmware   the fsw as Cortex-M4F firmware for QEMU mps2-an386 (fsw/firmware),
#                       into target/firmware, and its flash / RAM size
#   make run-pil        the same descent with the fsw firmware under QEMU in the loop
#                       (processor in the loop): out/$(SCENARIO)_pil.mcap and .json
#   make pil-test       the PIL tests (sil/tests/pil.rs, need qemu-system-arm): 600 s of
#                       blast_of_wind and a whole landing_site descent in PIL and in SIL,
#                       every message of both logs identical; Ctrl-C, kill, firmware failure
#   make pil-insn       instructions per fsw step of the firmware over a whole PIL descent of
#                       $(SCENARIO), counted by a QEMU plugin (tools/qemu-insn-per-tick.c; gcc)
#   make mcap-readers   install the MCAP readers of tools/mcap-readers: `npm ci` (@mcap/core,
#                       the reader of Foxglove and Lichtblick) and a Python venv .venv with
#                       requirements.txt (`mcap`); needs node, npm, python3 and its venv module
#   make log-readers-test  whether our logs play in the MCAP tools: a whole blast_of_wind and
#                       runs ended by SIGTERM and SIGHUP (SIL) and by SIGTERM (PIL; needs
#                       qemu-system-arm) (exit 143 / 129, a finished log) into
#                       $(OUT)/readers/, each read by `sil inspect --json` (mcap crate),
#                       @mcap/core's indexed reader and Python's mcap: every channel's count
#                       equal (tools/mcap-readers/check.sh); prints the full log's size
#   make fuzz-log       the log reader fuzzed for $(FUZZ_SECONDS) s (sil/tests/fuzz_log.rs):
#                       cuts, byte flips, garbage splices of a real log never panic and read
#                       an exact prefix (make fuzz-log FUZZ_SECONDS=600 FUZZ_SEED=7)
#   make log-identity   every built-in scenario flown for $(MAX_TIME_S) s by the sil of $(BASE)
#                       (default HEAD) and of the work tree: logs byte-identical, summaries
#                       identical but for wall_time_s (tools/log-identity.sh; builds $(BASE)
#                       in the worktree target/log-identity/base); make log-identity BASE=HEAD~3
#   make clean          remove target/ (host and embedded builds) and out/

CARGO ?= cargo
SCENARIO ?= blast_of_wind
OUT ?= out
EMBEDDED_TARGETS ?= thumbv7em-none-eabihf riscv32imac-unknown-none-elf
FIRMWARE ?= target/firmware/thumbv7em-none-eabihf/release/fsw-firmware
PYTHON ?= python3
READERS := tools/mcap-readers
FUZZ_SECONDS ?= 60
FUZZ_SEED ?= 0
BASE ?= HEAD
MAX_TIME_S ?= 600

.DEFAULT_GOAL := build
.PHONY: build run run-pil test test-campaigns bench doc fsw-embedded fsw-size fsw-firmware pil-test pil-insn mcap-readers log-readers-test fuzz-log log-identity clean

build:
	$(CARGO) build --release --workspace

run:
	mkdir -p $(OUT)
	$(CARGO) run --release -p sil --bin sil -- run --scenario $(SCENARIO) \
		--out $(OUT)/$(SCENARIO).mcap --summary $(OUT)/$(SCENARIO).json

test:
	$(CARGO) test --profile release-test --workspace

# Units in doc comments are written \[m\] (a bare [m] is an intra-doc link to nothing).
doc:
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps

test-campaigns:
	$(CARGO) test --release -p system-tests --test campaigns -- --ignored --nocapture

# Criterion benches (plant derivative/step, 600 s SIL runs), then the whole ballistic
# descent through `sil run` without and with MCAP: wall time and log size.
bench:
	$(CARGO) bench -p sil
	$(CARGO) build --release -p sil
	mkdir -p $(OUT)
	./target/release/sil run --scenario ballistic --quiet --summary $(OUT)/bench_nolog.json > /dev/null
	./target/release/sil run --scenario ballistic --quiet --out $(OUT)/bench.mcap --summary $(OUT)/bench_mcap.json > /dev/null
	@echo "full ballistic descent, no log:   $$(grep wall_time_s $(OUT)/bench_nolog.json)"
	@echo "full ballistic descent, MCAP log: $$(grep wall_time_s $(OUT)/bench_mcap.json)"
	@echo "MCAP size: $$(stat -c %s $(OUT)/bench.mcap) bytes"

# Per target: rustup's toolchain if `rustup target list --installed` has the target,
# otherwise Debian's rustc-web with -Zbuild-std=core (see tools/fsw-embedded.sh).
fsw-embedded:
	bash tools/fsw-embedded.sh build $(EMBEDDED_TARGETS)

fsw-size:
	bash tools/fsw-embedded.sh size $(EMBEDDED_TARGETS)

# fsw/firmware is its own Cargo workspace (excluded from the root one): thumbv7em only,
# same toolchain choice as fsw-embedded (see tools/fsw-firmware.sh).
fsw-firmware:
	bash tools/fsw-firmware.sh build

# Needs qemu-system-arm (Debian package).
run-pil: fsw-firmware
	mkdir -p $(OUT)
	$(CARGO) run --release -p sil --bin sil -- run --scenario $(SCENARIO) --pil --firmware $(FIRMWARE) \
		--out $(OUT)/$(SCENARIO)_pil.mcap --summary $(OUT)/$(SCENARIO)_pil.json

# Needs qemu-system-arm, gcc and llvm-nm-22. The plugin counts the instructions between the
# firmware's marks pil_step_begin / pil_step_end (the fsw step) and prints min / median /
# p99 / max into $(OUT)/$(SCENARIO)_insn.txt.
pil-insn: fsw-firmware
	mkdir -p $(OUT)
	gcc -O2 -shared -fPIC -o $(OUT)/insn-per-tick.so tools/qemu-insn-per-tick.c
	$(CARGO) build --release -p sil --bin sil
	begin=0x$$(llvm-nm-22 $(FIRMWARE) | awk '$$3 == "pil_step_begin" {print $$1}'); \
	end=0x$$(llvm-nm-22 $(FIRMWARE) | awk '$$3 == "pil_step_end" {print $$1}'); \
	./target/release/sil run --scenario $(SCENARIO) --quiet --pil --firmware $(FIRMWARE) \
		--qemu-arg=-plugin --qemu-arg=$(OUT)/insn-per-tick.so,begin=$$begin,end=$$end,out=$(OUT)/$(SCENARIO)_insn.txt \
		> /dev/null
	cat $(OUT)/$(SCENARIO)_insn.txt

# Needs qemu-system-arm. The PIL tests are #[ignore]d in `make test` (no QEMU needed there).
pil-test: fsw-firmware
	SIL_PIL_FIRMWARE=$(CURDIR)/$(FIRMWARE) $(CARGO) test --profile release-test -p sil --test pil -- --include-ignored

# node_modules and .venv are not committed (.gitignore); re-installed when the pins change.
mcap-readers: $(READERS)/node_modules/.installed $(READERS)/.venv/.installed

$(READERS)/node_modules/.installed: $(READERS)/package.json $(READERS)/package-lock.json
	cd $(READERS) && npm ci --no-audit --no-fund
	touch $@

$(READERS)/.venv/.installed: $(READERS)/requirements.txt
	$(PYTHON) -m venv $(READERS)/.venv
	$(READERS)/.venv/bin/python -m pip install --disable-pip-version-check -q -r $(READERS)/requirements.txt
	touch $@

# Every log is checked whatever the checks before say; the target fails if any fails (or
# a signalled run does not exit with 128 + the signal's number after finishing its log).
# SIL runs end by SIGTERM (143) and SIGHUP (129) after 3 s, a PIL run (the firmware under
# QEMU) by SIGTERM after 5 s.
log-readers-test: mcap-readers fsw-firmware
	$(CARGO) build --release -p sil --bin sil
	mkdir -p $(OUT)/readers
	rm -f $(OUT)/readers/*.mcap
	@status=0; \
	echo "== a whole blast_of_wind"; \
	./target/release/sil run --scenario blast_of_wind --quiet --out $(OUT)/readers/blast_of_wind.mcap \
		--summary $(OUT)/readers/blast_of_wind.json > /dev/null || status=1; \
	bash $(READERS)/check.sh $(OUT)/readers/blast_of_wind.mcap || status=1; \
	for case in "TERM 143 3 sigterm" "HUP 129 3 sighup" "TERM 143 5 pil_sigterm --pil --firmware $(FIRMWARE)"; do \
		set -- $$case; sig=$$1; want=$$2; after=$$3; name=$$4; shift 4; \
		echo "== blast_of_wind $$* ended by SIG$$sig after $$after s"; \
		rc=0; timeout --preserve-status -s $$sig $$after ./target/release/sil run --scenario blast_of_wind --quiet "$$@" \
			--out $(OUT)/readers/blast_of_wind_$$name.mcap > $(OUT)/readers/blast_of_wind_$$name.json || rc=$$?; \
		if [ $$rc -eq $$want ]; then echo "sil run: exit status $$want (SIG$$sig), as expected"; \
		else echo "FAIL: sil run ended by SIG$$sig: exit status $$rc, expected $$want"; status=1; fi; \
		bash $(READERS)/check.sh $(OUT)/readers/blast_of_wind_$$name.mcap || status=1; \
	done; \
	echo "full blast_of_wind log: $$(stat -c %s $(OUT)/readers/blast_of_wind.mcap) bytes ($(OUT)/readers/blast_of_wind.mcap)"; \
	if [ $$status -ne 0 ]; then echo "log-readers-test: FAILED"; exit 1; fi; \
	echo "log-readers-test: every log read alike by the three MCAP readers"

# #[ignore]d in `make test`; FUZZ_SEED picks the random stream (a failure prints its seed
# and case to re-run).
fuzz-log:
	FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_SEED=$(FUZZ_SEED) $(CARGO) test --profile release-test -p sil --test fuzz_log -- --ignored --nocapture

# Exit status 1 when a scenario's log or summary differs (named in the last line).
log-identity:
	MAX_TIME_S=$(MAX_TIME_S) CARGO=$(CARGO) bash tools/log-identity.sh $(BASE)

clean:
	$(CARGO) clean
	rm -rf $(OUT)

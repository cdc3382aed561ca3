#!/usr/bin/env bash
# Does a log play in the MCAP tools? Reads LOG with three independent MCAP readers and
# compares the message records of every channel (as stored: `/bus` counts bus blocks):
#   sil inspect LOG --json   the Rust `mcap` crate (stream, statistics and message
#                            indexes, checked against one another), plus the harness'
#                            own reader: no damage
#   read_indexed.mjs         @mcap/core's McapIndexedReader, the reader of Foxglove and
#                            Lichtblick (needs the chunks' message indexes)
#   read.py                  the Python `mcap` package's make_reader().iter_messages()
# Prints the counts side by side; exits 1, with the differing channels, unless every
# reader read the whole log and all three counts of every channel are equal.
#
# Usage: tools/mcap-readers/check.sh LOG.mcap
# Environment: SIL (default target/release/sil), NODE (default node), PYTHON (default
# tools/mcap-readers/.venv/bin/python, as `make mcap-readers` installs it).
# `make log-readers-test` installs the readers, flies the logs and runs this on them.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"

if [ $# -ne 1 ]; then
    echo "usage: $0 LOG.mcap" >&2
    exit 2
fi
log=$1
if [ ! -f "$log" ]; then
    echo "error: $log: no such file" >&2
    exit 2
fi

SIL=${SIL:-$root/target/release/sil}
NODE=${NODE:-node}
PYTHON=${PYTHON:-$here/.venv/bin/python}
for tool in "$SIL" "$PYTHON"; do
    if [ ! -x "$tool" ]; then
        echo "error: $tool is missing: build sil (cargo build --release -p sil) and install the readers (make mcap-readers)" >&2
        exit 2
    fi
done
if [ ! -d "$here/node_modules/@mcap/core" ]; then
    echo "error: $here/node_modules is missing: run \`make mcap-readers\` (npm ci in tools/mcap-readers)" >&2
    exit 2
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

failed=0
run_reader() {
    local name=$1 label=$2
    shift 2
    local rc=0
    "$@" >"$tmp/$name.json" 2>"$tmp/$name.err" || rc=$?
    if [ "$rc" -eq 0 ]; then
        return 0
    fi
    echo "FAIL: $label exited with status $rc:"
    sed 's/^/    /' "$tmp/$name.err"
    failed=1
}

echo "log: $log ($(stat -c %s "$log") bytes)"
run_reader sil "sil inspect --json" "$SIL" inspect "$log" --json
run_reader node "read_indexed.mjs (@mcap/core)" "$NODE" "$here/read_indexed.mjs" "$log"
run_reader python "read.py (mcap, Python)" "$PYTHON" "$here/read.py" "$log"

# Compare what each reader printed (a reader that failed contributes what it printed, if
# anything); the table goes to stdout, the verdict to the exit status.
"$PYTHON" - "$tmp" "$failed" <<'EOF'
import json
import os
import sys

tmp, failed = sys.argv[1], sys.argv[2] == "1"
readers = [
    ("sil", "sil inspect (mcap crate)"),
    ("node", "@mcap/core indexed"),
    ("python", "mcap (Python)"),
]
counts = {}
for key, _ in readers:
    try:
        with open(os.path.join(tmp, key + ".json")) as f:
            doc = json.load(f)
    except (OSError, ValueError):
        counts[key] = None
        continue
    if key == "sil":
        counts[key] = doc.get("mcap_channels")
        for e in doc.get("mcap", {}).get("errors", []):
            print(f"FAIL: sil inspect (mcap crate): {e}")
            failed = True
        if doc.get("damage") is not None:
            print(f"FAIL: sil inspect: the log is damaged: {doc['damage']['message']}")
            failed = True
    else:
        counts[key] = doc.get("channels")
        print(f"{key}: {doc.get('reader')}, {doc.get('chunks')} chunks")
for key, label in readers:
    if counts[key] is None:
        print(f"FAIL: {label} gave no counts")
        failed = True

topics = sorted({t for c in counts.values() if c for t in c})
width = max([len("channel")] + [len(t) for t in topics])
cols = [label for _, label in readers]
print(f"{'channel':<{width}}  " + "  ".join(f"{c:>24}" for c in cols))
differ = []
for t in topics:
    row = []
    for key, _ in readers:
        c = counts[key]
        row.append("-" if c is None else str(c.get(t, 0)))
    # A reader that gave no counts is a failure of its own (above), not a difference.
    same = len({v for v in row if v != "-"}) <= 1
    if not same:
        differ.append((t, row))
    print(f"{t:<{width}}  " + "  ".join(f"{v:>24}" for v in row) + ("" if same else "   <-- DIFFERS"))
if not topics:
    print("FAIL: no channel counted")
    failed = True
for t, row in differ:
    detail = ", ".join(f"{label} {v}" for (_, label), v in zip(readers, row))
    print(f"FAIL: {t}: {detail}")
if differ or failed:
    print("check: FAILED")
    sys.exit(1)
print(f"check: OK, {len(topics)} channels, every count equal across the three readers")
EOF

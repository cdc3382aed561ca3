#!/usr/bin/env bash
# The log-identity check: every built-in scenario flown by the sil of BASE_REV and by the
# sil of the work tree must give byte-identical MCAP logs and identical summaries (the
# `wall_time_s` line aside). Called by `make log-identity BASE=<rev>`.
#
#   tools/log-identity.sh [BASE_REV]      BASE_REV: any git revision, default HEAD (the
#                                         committed tree, against the work tree)
#
# 1. BASE_REV is checked out (detached) in the git worktree $DIR/base, created on the first
#    call and reused after (`git worktree add`; `git worktree remove target/log-identity/base`
#    drops it), and its sil is built there with CARGO_TARGET_DIR=$DIR/target-base.
# 2. The work tree's sil is built with CARGO_TARGET_DIR=$DIR/target-current (so target/
#    and its release build are left alone).
#    Both builds get SIL_GIT_REVISION=log-identity: the git revision is the one field of the
#    log that names the build (`sil` metadata record, `git_revision`); with it fixed, any
#    byte that differs comes from what the code does. (A BASE_REV older than sil/build.rs'
#    SIL_GIT_REVISION override would differ there alone.)
# 3. Every scenario of `sil scenarios` (first column; of both builds: one that only one of
#    them has fails the check) is flown by both binaries with
#    `--max-time-s $MAX_TIME_S --quiet --seed 0 --out ... --summary ...` into
#    $DIR/runs/{base,current}/SCENARIO.{mcap,json} (stderr in SCENARIO.err), one run at a
#    time; the logs are compared with cmp, the summaries with their `wall_time_s` line removed.
# 4. A table: scenario, size of the work tree's log in bytes, identical (yes / no and what
#    differs: log, with the base's size when it is another, and / or summary). Exit status 0 if every scenario is identical, 1 naming those that are not
#    (or whose run failed), 2 on a usage or build error.
#
# Environment: MAX_TIME_S (600), LOG_IDENTITY_PROFILE (release: the cargo profile of both
# builds), LOG_IDENTITY_DIR (target/log-identity), CARGO (cargo).
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$PWD

MAX_TIME_S=${MAX_TIME_S:-600}
PROFILE=${LOG_IDENTITY_PROFILE:-release}
DIR=${LOG_IDENTITY_DIR:-target/log-identity}
CARGO=${CARGO:-cargo}
case "$DIR" in /*) ;; *) DIR=$ROOT/$DIR ;; esac

die() { echo "log-identity: error: $*" >&2; exit 2; }
note() { echo "log-identity: $*" >&2; }

[ $# -le 1 ] || die "usage: $0 [BASE_REV]"
BASE=${1:-HEAD}
REV=$(git rev-parse --verify --quiet "$BASE^{commit}") || die "not a git revision: $BASE"

case "$PROFILE" in
    dev) PROFILE_DIR=debug ;;
    *) PROFILE_DIR=$PROFILE ;;
esac

WORKTREE=$DIR/base
mkdir -p "$DIR"

# The base worktree: created once, then moved to REV (forced: nothing in it is ours to keep).
git worktree prune
if git -C "$WORKTREE" rev-parse --is-inside-work-tree >/dev/null 2>&1 \
    && [ "$(git -C "$WORKTREE" rev-parse --show-toplevel)" = "$WORKTREE" ]; then
    git -C "$WORKTREE" checkout --quiet --detach --force "$REV"
    git -C "$WORKTREE" clean -fdxq
else
    [ ! -e "$WORKTREE" ] || die "$WORKTREE exists and is not a git worktree: remove it"
    git worktree add --quiet --detach "$WORKTREE" "$REV"
fi

build() { # build NAME SOURCE_DIR -> prints the sil binary's path
    local name=$1 src=$2 target=$DIR/target-$1
    note "building the sil of $name ($src) with profile $PROFILE into $target"
    (cd "$src" && SIL_GIT_REVISION=log-identity CARGO_TARGET_DIR=$target \
        "$CARGO" build --quiet --profile "$PROFILE" -p sil --bin sil) >&2 \
        || die "building the sil of $name failed"
    echo "$target/$PROFILE_DIR/sil"
}

BASE_SIL=$(build base "$WORKTREE")
CURRENT_SIL=$(build current "$ROOT")

scenarios() { "$1" scenarios | awk 'NF { print $1 }'; }
BASE_SCENARIOS=$(scenarios "$BASE_SIL") || die "listing the scenarios of the base sil"
CURRENT_SCENARIOS=$(scenarios "$CURRENT_SIL") || die "listing the scenarios of the work tree's sil"
ALL_SCENARIOS=$(printf '%s\n%s\n' "$BASE_SCENARIOS" "$CURRENT_SCENARIOS" | awk 'NF' | sort -u)
[ -n "$ALL_SCENARIOS" ] || die "no scenarios"

RUNS=$DIR/runs
rm -rf "$RUNS"
mkdir -p "$RUNS/base" "$RUNS/current"

has() { grep -qxF -- "$2" <<<"$1"; }

fly() { # fly SIL OUTDIR SCENARIO -> exit status of sil run
    local rc=0
    "$1" run --scenario "$3" --max-time-s "$MAX_TIME_S" --quiet --seed 0 \
        --out "$2/$3.mcap" --summary "$2/$3.json" >/dev/null 2>"$2/$3.err" || rc=$?
    return $rc
}

summary_equal() { # summary_equal A.json B.json
    cmp -s <(grep -v '"wall_time_s"' "$1") <(grep -v '"wall_time_s"' "$2")
}

note "base $BASE ($REV) against the work tree: $(wc -l <<<"$ALL_SCENARIOS") scenarios, --max-time-s $MAX_TIME_S --seed 0"
printf '%-40s %12s  %s\n' scenario "log bytes" identical
DIFFERING=()
while read -r s; do
    verdict=yes
    bytes=-
    if ! has "$BASE_SCENARIOS" "$s"; then
        verdict="no: not a scenario of the base"
    elif ! has "$CURRENT_SCENARIOS" "$s"; then
        verdict="no: not a scenario of the work tree"
    else
        rc_base=0; fly "$BASE_SIL" "$RUNS/base" "$s" || rc_base=$?
        rc_current=0; fly "$CURRENT_SIL" "$RUNS/current" "$s" || rc_current=$?
        [ -f "$RUNS/current/$s.mcap" ] && bytes=$(stat -c %s "$RUNS/current/$s.mcap")
        if [ "$rc_base" -ne 0 ] || [ "$rc_current" -ne 0 ]; then
            verdict="no: sil run exit status $rc_base (base), $rc_current (work tree); see $RUNS/*/$s.err"
        else
            what=()
            if ! cmp -s "$RUNS/base/$s.mcap" "$RUNS/current/$s.mcap"; then
                base_bytes=$(stat -c %s "$RUNS/base/$s.mcap")
                if [ "$base_bytes" = "$bytes" ]; then what+=(log); else what+=("log (base $base_bytes bytes)"); fi
            fi
            summary_equal "$RUNS/base/$s.json" "$RUNS/current/$s.json" || what+=(summary)
            if [ ${#what[@]} -gt 0 ]; then
                verdict="no: $(IFS=,; echo "${what[*]}" | sed 's/,/, /g')"
            fi
        fi
    fi
    printf '%-40s %12s  %s\n' "$s" "$bytes" "$verdict"
    [ "$verdict" = yes ] || DIFFERING+=("$s")
done <<<"$ALL_SCENARIOS"

if [ ${#DIFFERING[@]} -gt 0 ]; then
    echo "log-identity: FAILED: ${#DIFFERING[@]} scenario(s) differ from $BASE ($REV): ${DIFFERING[*]}"
    echo "log-identity: the logs and summaries are in $RUNS/base and $RUNS/current"
    exit 1
fi
echo "log-identity: every scenario's log and summary identical to $BASE ($REV) (--max-time-s $MAX_TIME_S)"

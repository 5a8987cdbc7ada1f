#!/usr/bin/env bash
# What a new user does, in one clone: the README's demo command (at the tiny preset, into
# its default ./btf-demo/), the same command again (it must resume, not recompute), then
# cargo commands of the workspace, which must still load; finally git must see nothing new
# in the clone (.gitignore covers every default output).
#
# The clone is a copy of this checkout's tracked and unignored files (so uncommitted work is
# checked too) at a fixed path under target/, with modification times kept. It builds into
# this checkout's target/ (in CI still empty of release builds when this runs): a second run
# compiles only the workspace's own crates again (see the trap below), and the Python
# package's release build (scripts/test-python.sh) reuses the dependencies compiled here
# instead of compiling them again.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
WORK="$ROOT/target/new-user"
CLONE="$WORK/clone"
export CARGO_TARGET_DIR="$ROOT/target"
unset RUST_LOG
# Cargo hashes workspace crates by their path relative to the workspace root, so the copy's
# crates are this checkout's: the copy's release build takes over their fingerprints, which
# then name the copy's sources, and `cargo build --release` here would keep the copy's binary
# however this checkout's sources change. Forget them when done: this checkout's next
# release build compiles its own crates again (the third-party ones stay shared).
trap 'rm -rf "$CARGO_TARGET_DIR"/release/.fingerprint/btf-*' EXIT
passed=0
failed=0

check() {
    local what="$1"
    shift
    if "$@"; then
        passed=$((passed + 1))
        echo "new-user: ok: $what"
    else
        failed=$((failed + 1))
        echo "new-user: FAILED: $what" >&2
    fi
}

rm -rf "$CLONE"
mkdir -p "$CLONE"
(cd "$ROOT" && git ls-files -z --cached --others --exclude-standard) |
    (cd "$ROOT" && xargs -0 -r sh -c 'for f; do [ -e "$f" ] && printf "%s\0" "$f"; done' sh) |
    tar -C "$ROOT" --null -T - -cf - | tar -C "$CLONE" -xf -
cd "$CLONE"
git init --quiet
git add -A
git -c user.name=new-user -c user.email=new-user@localhost commit --quiet -m clone

# The README's main command, at the tiny preset, into the default folder.
demo() { cargo run --quiet --release -p btf-cli -- demo --preset tiny 2>"$WORK/$1.err" >"$WORK/$1.out"; }
check "the demo runs in a fresh clone" demo demo1
check "the demo wrote ./btf-demo/report.md" test -f btf-demo/report.md
check "a second run of the demo succeeds" demo demo2
# Both classes of the tiny preset were finished by the first run, so the second reuses them.
check "the second run resumes from ./btf-demo/classes" \
    test "$(grep -c 'reusing the finished result' "$WORK/demo2.err")" -eq 2
check "cargo still loads the workspace" cargo metadata --quiet --no-deps --format-version 1 >/dev/null
check "cargo builds the workspace" cargo build --quiet --release -p btf-cli
untracked="$(git status --porcelain)"
check "git sees no new file after the demo" test -z "$untracked"
[[ -z "$untracked" ]] || echo "$untracked" >&2

for f in demo1.err demo2.err; do
    if ((failed > 0)); then
        echo "--- $f" >&2
        tail -n 20 "$WORK/$f" >&2
    fi
done
echo "new-user: $passed passed, $failed failed"
((failed == 0))

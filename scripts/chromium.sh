#!/usr/bin/env bash
# Headless Chromium for the viewer's browser test (btf-cli/tests/view.rs): Debian's
# `chromium`, installed with apt-get when missing. Prints the binary's path.
# Idempotent: with chromium on PATH (or BTF_CHROMIUM set) it installs nothing.
set -euo pipefail
# shellcheck source=scripts/apt.sh
source "$(dirname "$0")/apt.sh"

find_chromium() {
    if [[ -n "${BTF_CHROMIUM:-}" && -x "${BTF_CHROMIUM}" ]]; then
        echo "$BTF_CHROMIUM"
        return 0
    fi
    command -v chromium || command -v chromium-browser
}

# One install at a time (two checkouts' test runs may share a machine).
exec 9>"${TMPDIR:-/tmp}/sparse-btf-chromium.lock"
flock 9
if ! find_chromium >/dev/null; then
    apt_install chromium-setup chromium
fi
find_chromium || { echo "chromium-setup: no chromium on PATH after installing it" >&2; exit 1; }

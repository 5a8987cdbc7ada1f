# Sourced by the scripts that install what a test needs from Debian.
# apt_install WHO PACKAGE...: installs the packages with apt-get, as root or through sudo.
# Without apt-get (another system) it does nothing: the caller's own checks then name what
# is missing. apt-get's output goes to stderr: a caller's stdout may carry a result (a path).
apt_install() {
    local who="$1"
    shift
    [[ $# -gt 0 ]] && command -v apt-get >/dev/null || return 0
    local sudo=()
    [[ "$(id -u)" -eq 0 ]] || sudo=(sudo)
    echo "$who: installing $* with apt-get" >&2
    "${sudo[@]}" apt-get update -qq >&2 || { echo "$who: apt-get update failed" >&2; exit 1; }
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >&2 \
        || { echo "$who: apt-get install $* failed" >&2; exit 1; }
}

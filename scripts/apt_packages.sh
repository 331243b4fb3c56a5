# Sourced by the set-up scripts: apt_install PKG... installs the Debian packages of the list
# that are not installed yet (apt-get update first; sudo when not root), and says which.
apt_install() {
    local missing=() pkg sudo=""
    for pkg in "$@"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
            || missing+=("$pkg")
    done
    if ((${#missing[@]})); then
        [ "$(id -u)" -eq 0 ] || sudo="sudo"
        printf '==> %s\n' "apt-get update"
        $sudo apt-get update -q
        printf '==> %s\n' "apt-get install ${missing[*]}"
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends \
            "${missing[@]}"
    else
        printf '==> %s\n' "Debian packages already installed: $*"
    fi
}

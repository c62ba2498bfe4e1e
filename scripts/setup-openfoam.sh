#!/usr/bin/env bash
# Sets up the OpenFOAM route (DESIGN.md section 4), idempotent and cached:
#   1. Debian's `openfoam` package (v1912: binaries, shared libraries, no headers);
#   2. the headers of src/OpenFOAM, src/OSspecific/POSIX, src/finiteVolume and src/meshTools from
#      Debian's source package of the same version, each with a flat lnInclude link folder;
#   3. the project's own volume-averaged solver (templates/openfoam/solver/), compiled with plain
#      g++ against the installed libraries. It is rebuilt only when its source (or the flags, or
#      the OpenFOAM version) changes: a hash of those sits beside the binary.
#
# Everything built lands in $FRACSEAL_OPENFOAM_CACHE (default: .cache/openfoam in the repo):
#   bin/fracsealFoam   the solver the `openfoam` fluid backend runs
#   src/               the headers (about 30 MB), kept so a solver change rebuilds in seconds
#
# Exit status is non-zero, with a message naming what is missing or what failed, on any error.
set -euo pipefail

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
CACHE="${FRACSEAL_OPENFOAM_CACHE:-$ROOT/.cache/openfoam}"
SOLVER_SRC="$ROOT/templates/openfoam/solver"
SOLVER_NAME=fracsealFoam
WANT_VERSION=1912
HEADER_DIRS=(OpenFOAM OSspecific/POSIX finiteVolume meshTools)
# Flags that must match Debian's build of the libraries (DESIGN.md section 4).
CXXFLAGS=(-std=c++11 -m64 -DWM_DP -DWM_LABEL_SIZE=32 -DNoRepository -ftemplate-depth-100 -O3 -fPIC
    -Wno-old-style-cast -Wno-deprecated-declarations)
LDLIBS=(-Xlinker --add-needed -Xlinker --no-as-needed -lfiniteVolume -lmeshTools -lOpenFOAM -ldl -lm)
APT=(apt-get -y -q -o DPkg::Lock::Timeout=600)

say() { echo "setup-openfoam: $*"; }
die() {
    echo "setup-openfoam: ERROR: $*" >&2
    exit 1
}
t0=$SECONDS

# --- 0. where we are --------------------------------------------------------------------------
[ -r /etc/os-release ] || die "no /etc/os-release: this script supports Debian only"
. /etc/os-release
[ "${ID:-}" = debian ] || die "this is ${PRETTY_NAME:-an unknown system}; the script supports Debian (bookworm) only"
SUITE="${VERSION_CODENAME:-}"
[ -n "$SUITE" ] || die "cannot tell the Debian suite from /etc/os-release"
command -v g++ >/dev/null || die "g++ is missing (apt-get install g++)"
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi

apt_updated=
apt_update() {
    if [ -z "$apt_updated" ]; then
        say "apt-get update"
        $SUDO "${APT[@]}" update >/dev/null || die "apt-get update failed"
        apt_updated=1
    fi
}

# --- 1. the package ---------------------------------------------------------------------------
# (No `cmd | grep -q` or early-exiting awk below: with pipefail the writer's SIGPIPE would
# end the script silently.)
if [ "$(dpkg-query -W -f='${Status}' openfoam 2>/dev/null || true)" != "install ok installed" ]; then
    apt_update
    say "installing Debian's openfoam package"
    DEBIAN_FRONTEND=noninteractive $SUDO "${APT[@]}" install --no-install-recommends openfoam >/dev/null ||
        die "apt-get install openfoam failed"
fi
VERSION="$(dpkg-query -W -f='${Version}' openfoam)"
# The source version (a binary rebuild such as 1912.200626-1+b1 comes from source 1912.200626-1).
SRC_VERSION="$(dpkg-query -W -f='${source:Version}' openfoam)"
case "$VERSION" in
$WANT_VERSION*) ;;
*) die "openfoam $VERSION is installed; fracseal needs v$WANT_VERSION (Debian bookworm's)" ;;
esac
export WM_PROJECT_DIR=/usr/share/openfoam
command -v blockMesh >/dev/null || die "openfoam is installed but blockMesh is not on PATH"
LIBOF="$(ldconfig -p | awk '/libOpenFOAM\.so / && !found {print $NF; found = 1}')"
[ -n "$LIBOF" ] || LIBOF="$(dpkg -L openfoam 2>/dev/null | awk '/\/libOpenFOAM\.so$/ && !found {print; found = 1}' || true)"
[ -n "$LIBOF" ] || die "libOpenFOAM.so not found in the system library folders"
LIBDIR="$(dirname "$LIBOF")"
say "openfoam $VERSION on Debian $SUITE (libraries in $LIBDIR)"

# --- 2. the headers ---------------------------------------------------------------------------
HDR="$CACHE/src"
STAMP="$HDR/.version"
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$SRC_VERSION" ]; then
    say "fetching the headers from Debian's source package openfoam $SRC_VERSION"
    uris="$(apt-get source --print-uris "openfoam=$SRC_VERSION" 2>/dev/null || true)"
    if [[ "$uris" != *.dsc* ]]; then
        # apt needs a deb-src entry for the suite the binary came from.
        LIST=/etc/apt/sources.list.d/fracseal-deb-src.sources
        say "adding a deb-src entry for $SUITE ($LIST)"
        $SUDO tee "$LIST" >/dev/null <<EOF
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: $SUITE $SUITE-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
        apt_updated=
        apt_update
    fi
    command -v dpkg-source >/dev/null || {
        apt_update
        DEBIAN_FRONTEND=noninteractive $SUDO "${APT[@]}" install --no-install-recommends dpkg-dev >/dev/null ||
            die "apt-get install dpkg-dev (needed to unpack the source) failed"
    }
    WORK="$(mktemp -d)"
    trap 'rm -rf "$WORK"' EXIT
    (cd "$WORK" && apt-get -q source "openfoam=$SRC_VERSION" >"$WORK/source.log" 2>&1) ||
        die "apt-get source openfoam=$SRC_VERSION failed: $(tail -5 "$WORK/source.log")"
    TREE="$(find "$WORK" -mindepth 1 -maxdepth 1 -type d -name 'openfoam*' | head -1)"
    [ -n "$TREE" ] && [ -d "$TREE/src/OpenFOAM" ] || die "the unpacked source has no src/OpenFOAM"
    rm -rf "$HDR"
    mkdir -p "$HDR"
    for d in "${HEADER_DIRS[@]}"; do
        mkdir -p "$HDR/$(dirname "$d")"
        cp -a "$TREE/src/$d" "$HDR/$d" || die "copying src/$d failed"
    done
    # Flat lnInclude link folders, as wmakeLnInclude makes them: every source and header file of
    # the library under its bare name (the first one found wins on a clash).
    for d in "${HEADER_DIRS[@]}"; do
        lib="$HDR/$d"
        rm -rf "$lib/lnInclude"
        mkdir "$lib/lnInclude"
        (cd "$lib" && find . -path ./lnInclude -prune -o -type f \
            \( -name '*.[CHh]' -o -name '*.[ch]xx' -o -name '*.[ch]pp' -o -name '*.type' \) -print |
            sort | while read -r f; do
                b="$(basename "$f")"
                [ -e "lnInclude/$b" ] || ln -s "../${f#./}" "lnInclude/$b"
            done)
    done
    echo "$SRC_VERSION" >"$STAMP"
    rm -rf "$WORK"
    trap - EXIT
fi

# --- 3. the solver ----------------------------------------------------------------------------
[ -f "$SOLVER_SRC/$SOLVER_NAME.C" ] || die "solver source $SOLVER_SRC/$SOLVER_NAME.C is missing"
BIN="$CACHE/bin/$SOLVER_NAME"
HASH="$( (
    cd "$SOLVER_SRC" && cat $(ls | sort)
    echo "${CXXFLAGS[*]} ${LDLIBS[*]} $VERSION"
) | sha256sum | cut -d' ' -f1)"
if [ -x "$BIN" ] && [ "$(cat "$BIN.hash" 2>/dev/null)" = "$HASH" ]; then
    say "solver up to date: $BIN"
else
    say "compiling $SOLVER_NAME"
    mkdir -p "$CACHE/bin"
    INC=(-I"$SOLVER_SRC")
    for d in finiteVolume meshTools OpenFOAM OSspecific/POSIX; do INC+=(-I"$HDR/$d/lnInclude"); done
    LOG="$CACHE/bin/build.log"
    if ! g++ "${CXXFLAGS[@]}" "${INC[@]}" "$SOLVER_SRC/$SOLVER_NAME.C" -o "$BIN.tmp" \
        -L"$LIBDIR" "${LDLIBS[@]}" >"$LOG" 2>&1; then
        grep -m 20 -E "error|undefined" "$LOG" >&2 || tail -20 "$LOG" >&2
        die "compiling the solver failed (full log: $LOG)"
    fi
    mv "$BIN.tmp" "$BIN"
    echo "$HASH" >"$BIN.hash"
    say "built $BIN"
fi
# The binary must load its libraries and start (it prints its usage with -help).
WM_PROJECT_DIR=/usr/share/openfoam "$BIN" -help >/dev/null 2>&1 ||
    die "$BIN does not start: $(WM_PROJECT_DIR=/usr/share/openfoam "$BIN" -help 2>&1 | tail -3)"
say "done in $((SECONDS - t0)) s"

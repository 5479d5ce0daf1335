#!/usr/bin/env bash
# install-torcs.sh PREFIX [SOURCE_DIR]
#
# Builds and installs TORCS 1.3.7 with the SCR patch (the fmirus/torcs-1.3.7
# repository) and artpilot's own edits (scripts/torcs-patches/*.edit) into
# PREFIX, for console-mode runs (`PREFIX/bin/torcs -r race.xml`) driven by an
# SCR UDP client (scr_server robot, port 3001 + car index).
#
#   PREFIX      install prefix, e.g. /opt/torcs (created if absent)
#   SOURCE_DIR  a work tree or a bare git directory of that repository (detected
#               automatically). Given, it is used and nothing is cloned (offline
#               installs); without it the public repository is cloned.
#
# What it costs (measured on a 2-core VM): about 30 Debian packages (the build
# dependencies and torcs-data; apt may upgrade some installed system packages
# on the way), about 350 MB downloaded (packages, and the clone without
# SOURCE_DIR), and 3-5 minutes: ~55 s of packages, then configure, a serial make
# and the install. An upgrade of an older install (below) takes about 1 minute.
#
# Environment:
#   TORCS_BUILD_DIR  scratch build directory (default /tmp/torcs-build)
#   TORCS_FORCE=1    rebuild and reinstall from a fresh tree even if PREFIX is up
#                    to date
#   TORCS_SKIP_APT=1 do not install the Debian build dependencies
#
# Steps: apt-get install build deps (+ torcs-data, see below) -> get source ->
# fill in missing data blobs -> apply the edits of scripts/torcs-patches/ ->
# put the plain SCR server in place -> CFLAGS/CPPFLAGS/CXXFLAGS=-fPIC
# ./configure --prefix=PREFIX -> make (serial: parallel make fails in this tree)
# -> make install -> make datainstall -> the edits of the installed wrapper ->
# check the result. Logs go to $TORCS_BUILD_DIR/logs/.
#
# The edits (each file's header says what it changes and why): in-process
# restarts on `meta 1` in console mode (10, 20), no start countdown in console
# mode (30), and a wrapper that execs torcs-bin so that a crash is reported as
# one (40). scripts/torcs-patches/apply.py applies them and checks that each one
# applied.
#
# Reruns: a finished install leaves PREFIX/.torcs-scr-installed, which records
# the edits it has (`patch NAME HASH`). A rerun on an install that has them all
# only re-checks it. A rerun on an older install (one without some edits)
# applies the missing ones to the build tree in TORCS_BUILD_DIR and rebuilds
# incrementally; it never clones when that tree is there or SOURCE_DIR is given.
# An interrupted run resumes the same way.
set -euo pipefail

REPO_URL="https://github.com/fmirus/torcs-1.3.7.git"

log() { printf '[install-torcs %s] %s\n' "$(date +%H:%M:%S)" "$*"; }
die() { printf '[install-torcs] ERROR: %s\n' "$*" >&2; exit 1; }
trap 'rc=$?; [ $rc -ne 0 ] && printf "[install-torcs] FAILED (exit %s) at line %s: %s\n" "$rc" "$LINENO" "$BASH_COMMAND" >&2' ERR

usage() { echo "usage: $0 PREFIX [SOURCE_DIR]" >&2; exit 2; }
[ $# -ge 1 ] && [ $# -le 2 ] || usage
[ -n "$1" ] || usage

START=$(date +%s)
PATCH_DIR=$(cd "$(dirname "$0")/torcs-patches" && pwd) || die "scripts/torcs-patches/ not found beside $0"
EDITS=("$PATCH_DIR"/*.edit)
[ -e "${EDITS[0]}" ] || die "no edit files in $PATCH_DIR"
SOURCE_DIR=""
if [ $# -eq 2 ]; then
    [ -d "$2" ] || die "SOURCE_DIR $2 is not a directory"
    SOURCE_DIR=$(cd "$2" && pwd)
fi
mkdir -p "$1" || die "cannot create prefix $1"
PREFIX=$(cd "$1" && pwd)
BUILD_ROOT=${TORCS_BUILD_DIR:-/tmp/torcs-build}
SRC="$BUILD_ROOT/torcs-1.3.7"
LOGS="$BUILD_ROOT/logs"
STAMP="$PREFIX/.torcs-scr-installed"

log "prefix: $PREFIX"
log "build dir: $BUILD_ROOT"

check_install() {
    local ok=0
    for f in "$PREFIX/bin/torcs" "$PREFIX/lib/torcs/torcs-bin" \
             "$PREFIX/lib/torcs/drivers/scr_server/scr_server.so" \
             "$PREFIX/lib/torcs/lib/libtgf.so" \
             "$PREFIX/share/games/torcs/tracks/road/alpine-1/alpine-1.xml"; do
        if [ -e "$f" ]; then log "  ok: $f"; else echo "[install-torcs]   missing: $f" >&2; ok=1; fi
    done
    [ -x "$PREFIX/bin/torcs" ] || { echo "[install-torcs]   not executable: $PREFIX/bin/torcs" >&2; ok=1; }
    # The plain SCR server must not send the extra x/y/roll/pitch/yaw fields.
    if [ -e "$PREFIX/lib/torcs/drivers/scr_server/scr_server.so" ] &&
       grep -q speedGlobalX "$PREFIX/lib/torcs/drivers/scr_server/scr_server.so"; then
        echo "[install-torcs]   scr_server.so is the src/drivers variant (sends x/y/roll/pitch/yaw), not the plain one" >&2
        ok=1
    fi
    return $ok
}

# One `patch NAME HASH` line per edit file: what a stamp records and what this script installs.
wanted_patches() {
    local f
    for f in "${EDITS[@]}"; do
        printf 'patch %s %s\n' "$(basename "$f" .edit)" "$(sha256sum "$f" | cut -c1-12)"
    done
}

if [ -e "$STAMP" ] && [ "${TORCS_FORCE:-0}" != 1 ]; then
    missing=$(wanted_patches | grep -vxF -f <(grep '^patch ' "$STAMP" || true) || true)
    if [ -z "$missing" ]; then
        log "PREFIX already holds an install made by this script ($(head -1 "$STAMP")) with every edit; checking it (TORCS_FORCE=1 to redo)"
        check_install || die "existing install in $PREFIX is incomplete; rerun with TORCS_FORCE=1"
        log "nothing to do"
        exit 0
    fi
    log "PREFIX holds an older install ($(head -1 "$STAMP")); it lacks:"
    printf '%s\n' "$missing" | sed 's/^/[install-torcs]     /'
    log "applying them to the build tree and rebuilding incrementally"
    UPGRADE=1
fi
UPGRADE=${UPGRADE:-0}

# ---------------------------------------------------------------- 1. build deps
# From the repository README (Ubuntu 20.04 list) plus what configure.in really
# checks: Xxf86vm, Xext, SM, ICE, Xt, zlib. torcs-data is not a build
# dependency: it supplies data files missing from some copies of the repo.
DEPS="build-essential pkg-config git ca-certificates \
libglib2.0-dev libgl1-mesa-dev libglu1-mesa-dev freeglut3-dev libplib-dev \
libopenal-dev libalut-dev libvorbis-dev libxi-dev libxmu-dev libxrender-dev \
libxrandr-dev libxxf86vm-dev libxext-dev libx11-dev libsm-dev libice-dev \
libxt-dev libpng-dev zlib1g-dev torcs-data python3"
if [ "${TORCS_SKIP_APT:-0}" = 1 ]; then
    log "skipping apt-get (TORCS_SKIP_APT=1)"
else
    missing_pkgs=""
    for p in $DEPS; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing_pkgs="$missing_pkgs $p"
    done
    if [ -n "$missing_pkgs" ]; then
        SUDO=""
        if [ "$(id -u)" != 0 ]; then
            command -v sudo >/dev/null || die "need root (or sudo) to apt-get install:$missing_pkgs"
            SUDO=sudo
        fi
        log "apt-get update"
        $SUDO apt-get update -q || die "apt-get update failed"
        log "apt-get install:$missing_pkgs"
        # shellcheck disable=SC2086
        DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends $missing_pkgs \
            || die "apt-get install failed"
    else
        log "build dependencies already installed"
    fi
fi
for t in gcc g++ make git python3 sha256sum; do command -v $t >/dev/null || die "$t not found"; done

# ---------------------------------------------------------------- 2. source
mkdir -p "$BUILD_ROOT" "$LOGS"
if [ "${TORCS_FORCE:-0}" = 1 ] && [ -e "$SRC" ]; then
    log "TORCS_FORCE=1: removing old build tree $SRC"
    rm -rf "$SRC"
fi

# Files known to be absent from some copies of the repository (large blobs the
# mirror lacks). Debian's torcs-data package ships about half of them; the
# others are editing sources (.xcf images, source .ac models, a .xcf.bz2) that
# `make datainstall` copies but no race loads: for those an empty placeholder
# file is created so that datainstall completes.
KNOWN_GAPS="
data/cars/models/car1-stock1/car1-stock1.xcf
data/cars/models/car2-trb1/car2-trb1.xcf
data/cars/wheels/stock1-1/stock-1.xcf
data/data/music/torcs1.ogg
data/tracks/dirt/dirt-1/background.png
data/tracks/road/alpine-2/alpine-2-raceline.ac
data/tracks/road/alpine-2/alpine-2-shade.ac
data/tracks/road/alpine-2/alpine-2.ac
data/tracks/road/alpine-2/alpine-2.acc
data/tracks/road/brondehach/brondehach-shade.ac
data/tracks/road/brondehach/brondehach.acc
data/tracks/road/brondehach/shadow2.xcf.bz2
data/tracks/road/corkscrew/shadow2.png
data/tracks/road/corkscrew/shadow2.xcf
data/tracks/road/e-track-2/e-track-2-src.ac
data/tracks/road/e-track-2/e-track-2.acc
data/tracks/road/forza/forza-shad.ac
data/tracks/road/forza/forza.ac
data/tracks/road/forza/forza.acc
data/tracks/road/ruudskogen/ruudskogen.ac
data/tracks/road/ruudskogen/ruudskogen.acc
data/tracks/road/spring/spring.ac
data/tracks/road/spring/spring.acc
data/tracks/road/wheel-2/wheel-2.acc
"
GAPS_FILE="$BUILD_ROOT/missing-files.txt"

extract_bare() {  # $1 = bare git dir; extracts HEAD into $SRC, skipping absent blobs
    local gd=$1 n
    git --git-dir="$gd" rev-parse --verify -q HEAD >/dev/null || die "$gd has no HEAD commit"
    log "source: bare git directory $gd at $(git --git-dir="$gd" rev-parse --short HEAD)"
    git --git-dir="$gd" ls-tree -r HEAD | awk '$2=="blob"{print $3}' \
        | git --git-dir="$gd" cat-file --batch-check | awk '$2=="missing"{print $1}' > "$BUILD_ROOT/missing.sha"
    git --git-dir="$gd" ls-tree -r HEAD | awk -F'\t' 'NR==FNR{m[$1];next} {split($1,a," "); if (a[3] in m) print $2}' \
        "$BUILD_ROOT/missing.sha" - > "$GAPS_FILE"
    n=$(wc -l < "$GAPS_FILE")
    log "  $n file(s) have no blob in the git directory; extracting the rest"
    local ex=()
    while IFS= read -r p; do ex+=(":(exclude)$p"); done < "$GAPS_FILE"
    rm -rf "$SRC.tmp"; mkdir -p "$SRC.tmp"
    # git archive still prints "invalid object" for excluded absent blobs; filter it.
    git --git-dir="$gd" archive --format=tar HEAD -- . "${ex[@]}" 2> "$LOGS/archive.err" | tar -x -C "$SRC.tmp" \
        || { cat "$LOGS/archive.err" >&2; die "git archive from $gd failed"; }
    grep -v "invalid object" "$LOGS/archive.err" >&2 || true
    mv "$SRC.tmp" "$SRC"
}

from_source_dir() {
    # A bare git directory has HEAD/objects/refs at its top (it may lack a
    # config file, so `rev-parse --is-bare-repository` is not reliable).
    if [ -f "$SOURCE_DIR/HEAD" ] && [ -d "$SOURCE_DIR/objects" ] && [ -d "$SOURCE_DIR/refs" ] &&
       git --git-dir="$SOURCE_DIR" rev-parse --verify -q HEAD >/dev/null 2>&1; then
        extract_bare "$SOURCE_DIR"
    elif [ -f "$SOURCE_DIR/configure" ] && [ -d "$SOURCE_DIR/src/drivers" ]; then
        log "source: work tree $SOURCE_DIR"
        rm -rf "$SRC.tmp"; mkdir -p "$SRC.tmp"
        tar -C "$SOURCE_DIR" --exclude=.git -cf - . | tar -C "$SRC.tmp" -xf - || die "copying $SOURCE_DIR failed"
        mv "$SRC.tmp" "$SRC"
    else
        die "SOURCE_DIR $SOURCE_DIR is neither a bare git directory nor a TORCS work tree (no configure/src/drivers)"
    fi
}

get_source() {
    rm -rf "$SRC"
    : > "$GAPS_FILE"
    if [ -n "$SOURCE_DIR" ]; then
        from_source_dir
    else
        log "trying: git clone --depth 1 $REPO_URL"
        if GIT_TERMINAL_PROMPT=0 timeout 600 git clone -q --depth 1 "$REPO_URL" "$SRC" > "$LOGS/clone.log" 2>&1; then
            log "source: cloned from $REPO_URL"
        else
            rm -rf "$SRC"
            die "cannot clone $REPO_URL ($(tail -1 "$LOGS/clone.log")): give SOURCE_DIR, a copy of that repository"
        fi
    fi
    [ -f "$SRC/configure" ] && [ -d "$SRC/scr_server" ] || die "$SRC does not look like the SCR-patched TORCS 1.3.7 tree"
    touch "$SRC/.stamp-extracted"
}

if [ -e "$SRC/.stamp-extracted" ]; then
    log "source already extracted in $SRC (reusing)"
else
    [ "$UPGRADE" = 1 ] && log "the build tree $SRC is gone: extracting the source again (a full rebuild)"
    get_source
fi

# ---------------------------------------------------------------- 3. data gaps
# Absent files, or Git-LFS/annex pointer stubs, among the known gaps (and any
# file found without a blob above): take them from torcs-data, else placeholder.
DEBDATA=/usr/share/games/torcs
filled=0; placeholders=""
for p in $(printf '%s\n' $KNOWN_GAPS | cat - "$GAPS_FILE" | sort -u); do
    f="$SRC/$p"
    if [ -s "$f" ] && ! head -c 200 "$f" | grep -aq -e '^version https://git-lfs' -e '/annex/objects/'; then
        continue
    fi
    mkdir -p "$(dirname "$f")"
    rm -f "$f"
    if [ -s "$DEBDATA/${p#data/}" ]; then
        cp "$DEBDATA/${p#data/}" "$f"
        log "  data gap filled from torcs-data: $p"
    else
        : > "$f"
        placeholders="$placeholders $p"
        log "  data gap: empty PLACEHOLDER for $p (editing source; no race loads it)"
    fi
    filled=$((filled + 1))
done
log "data gaps handled: $filled"

# ---------------------------------------------------------------- 3b. artpilot's edits
# Applied to the source tree before the build (an edit already there is left as it is). A tree
# that holds an older version of an edit is extracted again, since an edit cannot be undone.
log "applying scripts/torcs-patches/ to the source tree"
if ! python3 "$PATCH_DIR/apply.py" source "$SRC" "${EDITS[@]}" > "$LOGS/edits.log" 2>&1; then
    cat "$LOGS/edits.log" >&2
    if grep -q "another version" "$LOGS/edits.log"; then
        log "the build tree holds an older version of an edit: extracting the source again"
        [ -n "$SOURCE_DIR" ] || [ ! -e "$STAMP" ] || log "(no SOURCE_DIR given: this clones the repository)"
        get_source
        python3 "$PATCH_DIR/apply.py" source "$SRC" "${EDITS[@]}" > "$LOGS/edits.log" 2>&1 \
            || { cat "$LOGS/edits.log" >&2; die "the edits do not apply to $SRC"; }
    else
        die "the edits do not apply to $SRC (see above)"
    fi
fi
sed 's/^/[install-torcs]   /' "$LOGS/edits.log"

# ---------------------------------------------------------------- 4. SCR server
# The SCR patch is installed by copying its scr_server directory into
# src/drivers/ (src/drivers/Makefile builds every subdirectory). Use the plain
# top-level scr_server/: the copy already under src/drivers/scr_server adds
# x/y/roll/pitch/yaw/speedGlobalX/Y sensor fields that our protocol lacks.
log "installing top-level scr_server/ into src/drivers/scr_server/"
mkdir -p "$SRC/src/drivers/scr_server"
cp -a "$SRC/scr_server/." "$SRC/src/drivers/scr_server/"
cmp -s "$SRC/scr_server/scr_server.cpp" "$SRC/src/drivers/scr_server/scr_server.cpp" || die "scr_server copy failed"
if grep -q speedGlobalX "$SRC/src/drivers/scr_server/scr_server.cpp"; then
    die "src/drivers/scr_server/scr_server.cpp still has the extra fields"
fi

# ---------------------------------------------------------------- 5. build
export CFLAGS="-fPIC" CPPFLAGS="-fPIC" CXXFLAGS="-fPIC"
cd "$SRC"
run_logged() {  # $1 = log name, rest = command
    local name=$1; shift
    log "running: $* (log: $LOGS/$name.log)"
    if ! "$@" > "$LOGS/$name.log" 2>&1; then
        echo "---- last 40 lines of $LOGS/$name.log ----" >&2
        tail -40 "$LOGS/$name.log" >&2
        die "'$*' failed; see $LOGS/$name.log"
    fi
}
if [ -e .stamp-configured ] && [ "$(cat .stamp-configured)" = "$PREFIX" ]; then
    log "already configured for $PREFIX"
else
    run_logged configure ./configure --prefix="$PREFIX"
    echo "$PREFIX" > .stamp-configured
fi
# Serial make: the recursive Makefiles race under -j.
run_logged make make -j1
[ -x src/linux/torcs-bin ] || die "make finished but src/linux/torcs-bin was not built"
run_logged make-install make -j1 install
if [ "$UPGRADE" = 1 ] && [ -e "$PREFIX/share/games/torcs/tracks/road/alpine-1/alpine-1.xml" ]; then
    log "data already installed (upgrade): skipping make datainstall"
else
    run_logged make-datainstall make -j1 datainstall
fi
# `make install` writes the wrapper anew: its edits are applied after it, every time.
python3 "$PATCH_DIR/apply.py" prefix "$PREFIX" "${EDITS[@]}" > "$LOGS/edits-prefix.log" 2>&1 \
    || { cat "$LOGS/edits-prefix.log" >&2; die "the edits of the installed wrapper do not apply"; }
sed 's/^/[install-torcs]   /' "$LOGS/edits-prefix.log"

# ---------------------------------------------------------------- 6. check
log "checking the install"
check_install || die "install in $PREFIX is incomplete"
python3 "$PATCH_DIR/apply.py" --check source "$SRC" "${EDITS[@]}" > /dev/null || die "an edit is missing from $SRC"
python3 "$PATCH_DIR/apply.py" --check prefix "$PREFIX" "${EDITS[@]}" > /dev/null || die "an edit is missing from $PREFIX"
# Each edited source was rebuilt and installed: the installed module is newer than its source.
for pair in "lib/torcs/drivers/scr_server/scr_server.so:src/drivers/scr_server/scr_server.cpp" \
            "lib/torcs/lib/libraceengine.so:src/libs/raceengineclient/racemain.cpp"; do
    [ "$PREFIX/${pair%%:*}" -nt "$SRC/${pair#*:}" ] || die "$PREFIX/${pair%%:*} is older than its edited source ${pair#*:}"
done
END=$(date +%s)
{
    echo "installed $(date -u +%Y-%m-%dT%H:%M:%SZ) from $SRC in $((END - START)) s"
    echo "source: ${SOURCE_DIR:-$REPO_URL}"
    wanted_patches
    [ -z "$placeholders" ] || echo "placeholders:$placeholders"
} > "$STAMP.tmp"
mv "$STAMP.tmp" "$STAMP"
log "done in $((END - START)) s: run e.g. $PREFIX/bin/torcs -r /absolute/path/race.xml"
[ -z "$placeholders" ] || log "note: empty placeholders were installed for:$placeholders"

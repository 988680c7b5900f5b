#!/usr/bin/env bash
# `make test-debian13`: the three test levels and the demo on Debian 13 (trixie,
# FreeCAD 1.0, Python 3.13, numpy 2), in a Debian 13 root beside this machine's system.
#
# The root is built once with debootstrap from Debian's archive (the mirror apt uses
# here), with the packages of scripts/ensure-debian-packages.sh, and kept in a cache
# folder outside the checkout (TP_DEBIAN13_ROOT, default
# /var/cache/threeplanes/debian13-root); later runs reuse it. It is built in a
# temporary folder beside it and renamed only when complete, so a build cut short is
# never reused. Every run copies the checkout (and ../shared beside it) to a
# world-readable folder of its own inside the root, runs `make test` and `make demo`
# there, and removes the copy.
#
# Everything mounted for the root (/proc, /sys, /dev, /dev/pts) is mounted in a mount
# namespace of the run's own (unshare --mount): the mounts vanish with the run however
# it ends, and a trap unmounts them as well. The tests run in a network namespace of
# their own too (loopback only): Xvfb's abstract sockets then cannot clash with a
# server of the host, and the tests cannot reach the network; and in a PID namespace:
# when the run is stopped, every process it started in the root ends with it.
#
# `scripts/debian13-root.sh --build` only builds the root (or adds missing packages).
# Needs root (chroot, mount), debootstrap, unshare and network access for the first
# build. When the root cannot be built, the script says so in one line and fails.
set -euo pipefail

checkout=$(cd "$(dirname "$0")/.." && pwd)
name=$(basename "$checkout")
self="$checkout/scripts/$(basename "$0")"
root=${TP_DEBIAN13_ROOT:-/var/cache/threeplanes/debian13-root}
suite=trixie
# Written last into a complete root (the build's date); packages added to the list
# later are installed into the root at the next run (ensure-debian-packages.sh).
stamp=.threeplanes-root-complete

say() { echo "test-debian13: $*"; }
fail() { echo "test-debian13: FAILED: $*" >&2; exit 1; }

# The first URI of Debian's archive (and of its security archive) in apt's sources.
host_mirror() {
  local want=$1 uri
  uri=$(cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list \
          /etc/apt/sources.list.d/*.sources 2>/dev/null \
        | grep -v '^[[:space:]]*#' \
        | grep -oE 'https?://[^ ]+/'"$want"'/?( |$)' | head -n 1 | tr -d ' ' || true)
  echo "${uri%/}"
}
mirror=${TP_DEBIAN13_MIRROR:-$(host_mirror debian)}
mirror=${mirror:-http://deb.debian.org/debian}
security=${TP_DEBIAN13_SECURITY:-$(host_mirror debian-security)}
security=${security:-http://deb.debian.org/debian-security}

# Mount what programs in the root need; the trap unmounts in reverse order.
mounted=()
unmount_all() {
  local i
  for ((i=${#mounted[@]}-1; i>=0; i--)); do umount -l "${mounted[i]}" 2>/dev/null || true; done
  mounted=()
}
mount_into() {  # mount_into DIR: /proc, /sys, /dev, /dev/pts of the host into DIR
  local dir=$1
  mount --make-rprivate / 2>/dev/null || true
  mount -t proc proc "$dir/proc";            mounted+=("$dir/proc")
  mount --bind /sys "$dir/sys";              mounted+=("$dir/sys")
  mount --bind /dev "$dir/dev";              mounted+=("$dir/dev")
  mount --bind /dev/pts "$dir/dev/pts";      mounted+=("$dir/dev/pts")
}
in_root() {  # in_root DIR CMD...: CMD in DIR with a clean environment
  local dir=$1; shift
  env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin \
      HOME=/root LANG=C.UTF-8 LC_ALL=C.UTF-8 TERM=dumb CI="${CI:-}" \
      DEBIAN_FRONTEND=noninteractive chroot "$dir" "$@"
}

# ---- inside the build's mount namespace ------------------------------------------
build_failed() {  # build_failed LOG WHAT: LOG's end, and WHAT for the run's one line
  tail -n 20 "$1" >&2
  echo "$2" > "$dir.failed"
  exit 1
}
build_inside() {  # build_inside TMPDIR
  local dir=$1
  trap unmount_all EXIT
  say "debootstrap $suite from $mirror into $dir"
  debootstrap --variant=minbase "$suite" "$dir" "$mirror" \
    > "$dir.debootstrap.log" 2>&1 \
    || build_failed "$dir.debootstrap.log" "debootstrap $suite from $mirror failed"
  rm -f "$dir.debootstrap.log"
  cat > "$dir/etc/apt/sources.list" <<EOF
deb $mirror $suite main
deb $mirror $suite-updates main
deb $security $suite-security main
EOF
  # No service starts inside the root while packages are installed.
  printf '#!/bin/sh\nexit 101\n' > "$dir/usr/sbin/policy-rc.d"
  chmod 755 "$dir/usr/sbin/policy-rc.d"
  cp /etc/resolv.conf "$dir/etc/resolv.conf" 2>/dev/null || true
  [ -s "$dir/etc/hosts" ] || printf '127.0.0.1 localhost\n::1 localhost\n' > "$dir/etc/hosts"
  mount_into "$dir"
  mkdir -p "$dir/tmp/tp-setup"
  cp "$checkout/scripts/ensure-debian-packages.sh" "$dir/tmp/tp-setup/"
  say "installing the project's packages in the root (apt-get, the longest part)"
  in_root "$dir" /tmp/tp-setup/ensure-debian-packages.sh > "$dir.packages.log" 2>&1 \
    || build_failed "$dir.packages.log" "installing the packages in the root failed"
  rm -f "$dir.packages.log"
  in_root "$dir" apt-get clean
  rm -rf "$dir/tmp/tp-setup"
  unmount_all
}

# ---- inside the test run's mount and network namespace ---------------------------
run_make() {  # run_make RUNDIR LOG [VAR=VALUE...] TARGET: make TARGET in the copy, to LOG
  local rundir=$1 log=$2 inner; shift 2
  inner=${rundir#"$root"}
  in_root "$root" env "${@:1:$#-1}" make --no-print-directory -C "$inner/$name" "${@: -1}" \
    > "$log" 2>&1
}

run_inside() {  # run_inside RUNDIR (a folder inside the root, seen from the host)
  local rundir=$1 inner rc=0
  inner=${rundir#"$root"}
  trap unmount_all EXIT
  ip link set lo up
  mount_into "$root"
  # make test's output as it comes (the longest part), the rest to logs.
  in_root "$root" make --no-print-directory -C "$inner/$name" test 2>&1 \
    | tee "$rundir/test.log" || rc=1
  run_make "$rundir" "$rundir/cross-root.log" TP_TEST_SELECT=tp_doc_crossversion \
    TP_CROSS_OPEN_DIR="$inner/cross/host" TP_CROSS_SAVE_DIR="$inner/cross/root" \
    test-document || rc=1
  if run_make "$rundir" "$rundir/demo.log" demo; then echo passed; else echo FAILED; rc=1; fi \
    > "$rundir/demo.status"
  unmount_all
  return $rc
}

# Packages added to the list since the root was built (quick when none is missing).
ensure_inside() {
  trap unmount_all EXIT
  mount_into "$root"
  cp "$checkout/scripts/ensure-debian-packages.sh" "$root/tmp/tp-ensure-packages.sh"
  # apt's output to a log: its first line (what is installed) and, on failure, its end
  in_root "$root" /tmp/tp-ensure-packages.sh > "$root.packages.log" 2>&1 && rc=0 || rc=$?
  if [ -s "$root.packages.log" ]; then
    head -n 1 "$root.packages.log" | sed 's/^/test-debian13: in the root: /'
    [ $rc -eq 0 ] || tail -n 20 "$root.packages.log" >&2
  fi
  rm -f "$root/tmp/tp-ensure-packages.sh" "$root.packages.log"
  unmount_all
  return $rc
}

case "${1:-}" in
  --build-inside)  build_inside "$2"; exit 0 ;;
  --ensure-inside) ensure_inside; exit $? ;;
  --run-inside)    run_inside "$2"; exit $? ;;
esac

# ---- the run ----------------------------------------------------------------------
[ "$(id -u)" -eq 0 ] || fail "needs root (chroot and mount); run it as root or with sudo"
if ! command -v debootstrap >/dev/null && command -v apt-get >/dev/null; then
  say "installing debootstrap"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >/dev/null 2>&1 \
    || { apt-get update -q >/dev/null 2>&1 && \
         DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >/dev/null 2>&1; } \
    || true
fi
for tool in debootstrap unshare chroot mount ip flock; do
  command -v "$tool" >/dev/null || fail "$tool is missing (apt-get install debootstrap util-linux iproute2)"
done
mkdir -p "$(dirname "$root")"
# One build or package installation at a time (apt holds a lock of its own in the
# root): a second run waits for the first and reuses its root.
exec 9> "$root.lock"
flock 9
if [ ! -f "$root/$stamp" ]; then
  start=$(date +%s)
  for old in "$root" "$root".build.*; do
    [ -e "$old" ] || continue
    # Never delete through a mount: a folder with something mounted in it stays.
    if grep -q " $old[/ ]" /proc/mounts; then fail "$old has mounts in it; unmount them first"; fi
    say "removing $old (an incomplete build)"
    rm -rf --one-file-system "$old"
  done
  tmp=$(mktemp -d "$root.build.XXXXXX")
  chmod 755 "$tmp"
  if ! unshare --mount -- bash "$self" --build-inside "$tmp"; then
    why=$(cat "$tmp.failed" 2>/dev/null || echo "see above")
    rm -rf --one-file-system "$tmp" "$tmp".*
    fail "the Debian 13 root could not be built: $why"
  fi
  date -u '+%F %H:%M UTC' > "$tmp/$stamp"
  mv "$tmp" "$root"
  say "built $root in $(( $(date +%s) - start )) s"
else
  say "reusing $root (built $(cat "$root/$stamp"))"
fi
unshare --mount -- bash "$self" --ensure-inside \
  || fail "the project's packages could not be installed in $root"
flock -u 9
if [ "${1:-}" = --build ]; then say "$root is ready"; exit 0; fi

# The checkout, without its build output and history, and ../shared beside it, in a
# world-readable folder of the run's own (the tests run the CLI as user nobody too);
# its logs and screenshots are kept in build/debian13 of the checkout.
mkdir -p "$root/srv/threeplanes"
chmod 755 "$root/srv" "$root/srv/threeplanes"
# A run killed outright (SIGKILL) leaves its copy: removed a day later.
find "$root/srv/threeplanes" -mindepth 1 -maxdepth 1 -name 'run.*' -mmin +1440 \
  -exec rm -rf --one-file-system {} +
rundir=$(mktemp -d "$root/srv/threeplanes/run.XXXXXX")
# Stopped, the run ends the namespace of the tests (unshare's child, and with it every
# process in the root, is killed when unshare is) and removes its folder.
inside=""
trap '[ -z "$inside" ] || kill -KILL "$inside" 2>/dev/null; rm -rf --one-file-system "$rundir"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
mkdir -p "$rundir/$name" "$rundir/cross/host" "$rundir/cross/root"
tar -C "$checkout" --exclude=./build --exclude=./.git --exclude=./demo-output -cf - . \
  | tar -C "$rundir/$name" -xf -
if [ -d "$checkout/../shared" ]; then
  mkdir -p "$rundir/shared"
  tar -C "$checkout/../shared/" -cf - . | tar -C "$rundir/shared" -xf -
fi
chmod -R a+rX "$rundir"
chmod 755 "$rundir"

versions() {  # versions [ROOT]: FreeCAD, Python and numpy of the host or of the root
  ${1:+chroot "$1"} sh -c 'printf "FreeCAD %s, " "$(dpkg-query -W -f="\${Version}" freecad \
    2>/dev/null | sed "s/+.*//")"; /usr/bin/python3 -c "import sys, numpy; \
    print(\"Python\", sys.version.split()[0] + \", numpy\", numpy.__version__)"'
}
host_versions=$(versions)
root_versions=$(versions "$root")
host_cross() {  # host_cross LOG VAR=VALUE...: the cross-version document test on the host
  local log=$1; shift
  env "$@" TP_TEST_SELECT=tp_doc_crossversion make --no-print-directory -C "$checkout" \
    test-document > "$log" 2>&1
}
rc=0
# The host's FreeCAD saves a document for the root's to open, and opens the root's.
host_cross "$rundir/cross-host-save.log" TP_CROSS_SAVE_DIR="$rundir/cross/host" || rc=1
say "make test, make demo and the cross-version documents in the Debian 13 root ($root_versions)"
start=$(date +%s)
# In the background and waited for: a signal to this script is handled at once.
unshare --mount --net --pid --fork --kill-child -- bash "$self" --run-inside "$rundir" &
inside=$!
wait "$inside" || rc=1
inside=""
host_cross "$rundir/cross-host-open.log" TP_CROSS_OPEN_DIR="$rundir/cross/root" || rc=1
# The logs and the GUI's screenshots stay in the checkout's build folder.
keep="$checkout/build/debian13"
rm -rf "$keep"
mkdir -p "$keep"
cp "$rundir"/*.log "$keep/"
[ ! -d "$rundir/$name/build/screenshots" ] || cp -r "$rundir/$name/build/screenshots" "$keep/"

# The summary: each level's closing line, and the end of any other log that failed.
closing() {  # closing LOG PATTERN: the last line of LOG matching PATTERN
  grep -E "$2" "$1" 2>/dev/null | tail -n 1 | sed 's/^=* *//; s/ *=*$//'
}
level() {  # level LOG document|gui: the closing line of that level of make test's LOG
  # test-gui's command line is echoed by make, test-document's is not.
  awk -v want="$2" '/tests\/run_gui_tests\.sh$/ {gui = 1}
    /^freecad: / {if (gui) g = $0; else d = $0}
    END {line = (want == "gui") ? g : d; print (line == "" ? "no closing line (see above)" : line)}' \
    "$1" 2>/dev/null
}
for log in cross-host-save cross-root cross-host-open; do
  grep -qE '^freecad: [1-9][0-9]* passed, 0 failed' "$rundir/$log.log" \
    || { echo "---- $log.log"; tail -n 40 "$rundir/$log.log"; }
done
demo=$(cat "$rundir/demo.status" 2>/dev/null || echo "not run")
[ "$demo" = passed ] || { echo "---- demo.log"; tail -n 40 "$rundir/demo.log" 2>/dev/null; }
cat <<SUMMARY
test-debian13: summary ($(( $(date +%s) - start )) s in the root)
  Debian 13 root: $root_versions
  engine (pytest):       $(closing "$rundir/test.log" '^=* ?[0-9]+ (passed|failed|error)')
  document (freecadcmd): $(level "$rundir/test.log" document)
  GUI (Xvfb):            $(level "$rundir/test.log" gui)
  make demo:             $demo
  saved by the host ($host_versions), opened in the root: $(closing "$rundir/cross-root.log" '^freecad: ')
  saved in the root, opened by the host: $(closing "$rundir/cross-host-open.log" '^freecad: ')
SUMMARY
if [ $rc -eq 0 ]; then say "passed on Debian 13"; else say "FAILED on Debian 13"; fi
exit $rc

#!/bin/sh
# Installs hullcast: the binaries of a build, the systemd units, example
# configurations, the udev rule example and the firmware notes.
#
#   scripts/install.sh [BUILD_DIR]        (default: build)
#
# A relative BUILD_DIR (or $BUILD) is taken from the repository root, as
# make passes it, whatever the caller's folder.
#
# DESTDIR    staging root for packages (default: empty, the live system)
# PREFIX     /usr/local; binaries in PREFIX/bin, units in
#            PREFIX/lib/systemd/system, notes in PREFIX/share/doc/hullcast
# SYSCONFDIR /etc; configurations in SYSCONFDIR/hullcast
# UNITDIR    override the systemd unit directory
#
# Configurations are installed as *.example only: a running rig's settings
# are never overwritten. Nothing is started or reloaded.
set -eu

here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-${BUILD:-build}}
case $build in
/*) ;;
*) build=$here/$build ;;
esac
destdir=${DESTDIR:-}
prefix=${PREFIX:-/usr/local}
sysconfdir=${SYSCONFDIR:-/etc}
bindir=$prefix/bin
unitdir=${UNITDIR:-$prefix/lib/systemd/system}
docdir=$prefix/share/doc/hullcast
datadir=$prefix/share/hullcast
fw=$here/firmware

case $prefix in
/*) ;;
*) echo "install.sh: PREFIX must be an absolute path: $prefix" >&2; exit 2 ;;
esac

set -- "$build"/bin/hullcast-*
if [ ! -e "$1" ]; then
  echo "install.sh: no binaries in $build/bin (run make first)" >&2
  exit 1
fi

install -d "$destdir$bindir" "$destdir$unitdir" "$destdir$sysconfdir/hullcast" \
  "$destdir$docdir" "$destdir$datadir/udev"
for b in "$@"; do
  [ -f "$b" ] && [ -x "$b" ] || continue
  install -m 0755 "$b" "$destdir$bindir/"
  echo "  $bindir/$(basename "$b")"
done

# Units name the installed paths.
for u in hullcast-node@.service hullcast-fuse.service; do
  sed -e "s|@BINDIR@|$bindir|g" -e "s|@SYSCONFDIR@|$sysconfdir|g" \
    -e "s|@DOCDIR@|$docdir|g" "$fw/$u" >"$destdir$unitdir/$u.tmp"
  chmod 0644 "$destdir$unitdir/$u.tmp"
  mv "$destdir$unitdir/$u.tmp" "$destdir$unitdir/$u"
  echo "  $unitdir/$u"
done

for c in node-0.conf.example fuse.conf.example; do
  install -m 0644 "$fw/$c" "$destdir$sysconfdir/hullcast/$c"
  echo "  $sysconfdir/hullcast/$c"
done
install -m 0644 "$fw/99-hullcast-cameras.rules.example" "$destdir$datadir/udev/"
install -m 0644 "$fw/README.md" "$destdir$docdir/firmware.md"
echo "  $datadir/udev/99-hullcast-cameras.rules.example"
echo "  $docdir/firmware.md"
if [ -z "$destdir" ]; then
  echo "next: the hullcast user in groups video and gpio ($docdir/firmware.md),"
  echo "      copy $sysconfdir/hullcast/*.example to *.conf, edit, then"
  echo "      systemctl daemon-reload && systemctl enable --now hullcast-node@0"
fi

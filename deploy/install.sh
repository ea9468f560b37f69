#!/bin/sh
# Installs the pneuservo process set on a rig PC: binaries, systemd units, config and the
# `pneuservo` system user. Idempotent: running it again changes nothing that is already in place,
# and an existing /etc/pneuservo/pneuservo.toml (the rig's own config) is never overwritten.
#
#   deploy/install.sh [--dry-run] [--root DIR]
#
# --dry-run  print what would be done, do nothing
# --root DIR install below DIR (for packaging or a test); no user, no systemctl
# Run from the repository root after `cargo build --release --workspace`, and AFTER the board's
# library (libcomedi0, whose postinst creates the group iocard; or Advantech's DAQNavi): the
# pneuservo user is added to the device groups that exist when this runs (PNEUSERVO_DEVICE_GROUPS,
# default "iocard plugdev"); a group created later needs this script run again.
set -eu

DRY=0
ROOT=""
while [ $# -gt 0 ]; do
    case "$1" in
        --dry-run) DRY=1 ;;
        --root) shift; ROOT="${1:?--root needs a directory}" ;;
        -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
        *) echo "install.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done

run() {
    if [ "$DRY" = 1 ]; then echo "would run: $*"; else "$@"; fi
}

BIN="$ROOT/usr/local/bin"
ETC="$ROOT/etc/pneuservo"
UNITS="$ROOT/etc/systemd/system"
STATE="$ROOT/var/lib/pneuservo/runs"
BINARIES="pneuservo pneuservo-plant pneuservo-estimator pneuservo-observer pneuservo-controller pneuservo-logger pneuservo-daq pneuservo-viewer"

for b in $BINARIES; do
    [ -x "target/release/$b" ] || { echo "install.sh: target/release/$b missing: run cargo build --release --workspace from the repository root" >&2; exit 1; }
done

# Copies $1 to $2 unless $2 already has the same content.
put() {
    mode="$1"; src="$2"; dst="$3"
    if [ -f "$dst" ] && cmp -s "$src" "$dst"; then
        echo "up to date: $dst"
    else
        run install -D -m "$mode" "$src" "$dst"
    fi
}

if [ -z "$ROOT" ]; then
    if id pneuservo >/dev/null 2>&1; then
        echo "user pneuservo exists"
    else
        run useradd --system --no-create-home --home-dir /var/lib/pneuservo --shell /usr/sbin/nologin pneuservo
    fi
    # comedi's device files belong to group iocard on Debian (created by libcomedi0's postinst);
    # USB boards often to plugdev.
    for g in ${PNEUSERVO_DEVICE_GROUPS:-iocard plugdev}; do
        if ! getent group "$g" >/dev/null 2>&1; then
            echo "note: group $g does not exist: the daq unit cannot open a device of that group. If the board's package creates it (iocard: libcomedi0), install that package, then run install.sh again"
        elif id -nG pneuservo 2>/dev/null | tr ' ' '\n' | grep -qx "$g"; then
            echo "user pneuservo is in group $g"
        else
            run usermod -a -G "$g" pneuservo
        fi
    done
fi

for b in $BINARIES; do put 755 "target/release/$b" "$BIN/$b"; done
for f in deploy/systemd/*; do put 644 "$f" "$UNITS/$(basename "$f")"; done
put 644 deploy/iceoryx2.toml "$ETC/iceoryx2.toml"
if [ -f "$ETC/pneuservo.toml" ]; then
    echo "kept the rig's config: $ETC/pneuservo.toml (the template is deploy/pneuservo.toml)"
else
    run install -D -m 644 deploy/pneuservo.toml "$ETC/pneuservo.toml"
fi
if [ -d "$STATE" ]; then echo "up to date: $STATE"; else run install -d -m 750 "$STATE"; fi
if [ -z "$ROOT" ]; then
    run chown pneuservo:pneuservo "$STATE"
    run systemctl daemon-reload
    echo "next: pneuservo rig check --config /etc/pneuservo/pneuservo.toml, then sudo systemctl enable --now pneuservo.target"
fi

#!/usr/bin/env bash
# Lays out the root filesystem of the gaitplan runtime image in DEST: the
# binary at /usr/local/bin/gaitplan plus exactly the shared libraries `ldd`
# lists for it and the dynamic loader, nothing else (no shell, no libc
# tools). Used by deploy/Dockerfile's builder stage and by
# deploy/container-check.sh, so both images hold the same files.
#
#   deploy/rootfs.sh BINARY DEST
set -euo pipefail
bin=${1:?usage: rootfs.sh BINARY DEST}
dest=${2:?usage: rootfs.sh BINARY DEST}

mkdir -p "$dest/usr/local/bin" "$dest/etc"
cp "$bin" "$dest/usr/local/bin/gaitplan"

# `ldd` lines: "libc.so.6 => /lib/x86_64-linux-gnu/libc.so.6 (0x…)" and the
# loader as "/lib64/ld-linux-x86-64.so.2 (0x…)"; linux-vdso has no file.
ldd "$bin" | awk '/=>/ && $3 ~ /^\// {print $3} !/=>/ && $1 ~ /^\// {print $1}' |
  while read -r lib; do
    mkdir -p "$dest$(dirname "$lib")"
    cp -L "$lib" "$dest$lib"
    echo "rootfs: $lib"
  done

# The image's non-root user, so that tools showing names have one (the
# image runs as the numeric USER 10001:10001 either way).
echo 'gaitplan:x:10001:10001:gaitplan:/nonexistent:/sbin/nologin' > "$dest/etc/passwd"
echo 'gaitplan:x:10001:' > "$dest/etc/group"

#!/usr/bin/env bash
# Installs what tests/simd_paths.rs needs to run the AVX-512 path under emulation where the
# processor lacks AVX-512 (tests/emulated/mod.rs): Bochs, which emulates AVX-512, with its
# firmware; the tools that build the guest's boot disk and initramfs; busybox for its shell; and
# a Debian kernel, extracted to /usr/local/share/fre-emulation/vmlinuz (not installed: the host
# boots nothing). Debian 12, as root; idempotent.
#
#   scripts/emulation/install.sh
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
# bochs-term satisfies bochs's need for a display library with no X or GTK; the guest uses the
# built-in rfb display, which waits for no viewer.
apt-get install -y -qq --no-install-recommends bochs bochs-term bochsbios vgabios syslinux \
    syslinux-common mtools dosfstools busybox-static cpio binutils >/dev/null
dest=/usr/local/share/fre-emulation
[ -f "$dest/vmlinuz" ] && exit 0
# The kernel the linux-image-amd64 metapackage names today.
package=$(apt-cache depends linux-image-amd64 | awk '/Depends: linux-image-[0-9]/ {print $2; exit}')
[ -n "$package" ] || { echo "install.sh: no kernel package behind linux-image-amd64" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# apt-get download writes to the current folder; as root it warns that _apt cannot reach it.
(cd "$tmp" && apt-get download -qq "$package" 2>/dev/null)
dpkg-deb --fsys-tarfile "$tmp"/*.deb | tar -x -C "$tmp" --wildcards './boot/vmlinuz-*'
install -D -m 644 "$tmp"/boot/vmlinuz-* "$dest/vmlinuz"
echo "install.sh: $package's kernel at $dest/vmlinuz"

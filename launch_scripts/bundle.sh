#!/usr/bin/env bash
# The vehicle-side bundle, to unpack on the vehicle's computer: policy_node,
# reward_node and bag_record (release, stripped), the shipped models, parameter files
# for a COLA2 vehicle, systemd units and an installer, as one tarball; for this
# machine's x86_64, or cross-compiled for aarch64 (the ARM computers many vehicles
# carry). Then it checks what it built: each binary's --help, and `policy_node check`
# loading every shipped model through the contract check, natively or (aarch64) under
# qemu-user. The aarch64 build uses Debian's cross gcc and glibc (the binaries need
# glibc >= 2.35 on the vehicle: Debian 12, Ubuntu 22.04 or newer), and builds Rust's std for
# aarch64 from Debian's rust-src of exactly this rustc's version (rustup cannot fetch
# the aarch64 std here): about 18 min the first time on two cores, minutes after.
#
# usage: launch_scripts/bundle.sh [--target x86_64|aarch64] [--out DIR]
#   --target T  x86_64 (default: this machine) or aarch64
#   --out DIR   where the tarball goes (default dist/)
# Environment: AUV_CROSS_DIR (default ~/.cache/auv/cross: the cross sources, fetched
# once), AUV_CROSS_TARGET_DIR (default ~/.cache/auv/target-aarch64: the aarch64 build).
set -euo pipefail
script=bundle.sh
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
target=x86_64
out=dist
while [[ $# -gt 0 ]]; do
    case "$1" in
        --target) target=$2; shift ;;
        --out) out=$2; shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
version=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -n 1)
bins=(policy_node reward_node bag_record)
packages=(-p auv_policy --bin policy_node -p auv_reward --bin reward_node -p auv_bag --bin bag_record)
say() { echo "$script: $*" >&2; }

# Debian packages, installed when a command they bring is missing.
need_apt() {
    local cmd=$1; shift
    command -v "$cmd" >/dev/null && return 0
    say "installing $* (Debian packages)"
    local sudo=
    [[ $(id -u) == 0 ]] || sudo=sudo
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "$@" >&2
}

# The Rust library sources of this rustc's version, from Debian (checked by sha256).
rust_src() {
    local rustc_version deb sha
    rustc_version=$(rustc -V | cut -d' ' -f2)
    case "$rustc_version" in
        1.95.0)
            deb=rust-src_1.95.0+dfsg1-2~bpo13+1_all.deb
            sha=7b76db5b880a77f9e52975d2baa6209d2f76d2c9c2789515c3088cb960e2c83b ;;
        *)
            say "the aarch64 std is built from Debian's rust-src of rustc $rustc_version, which this script does not know yet: add its .deb and sha256 to rust_src()"
            exit 1 ;;
    esac
    local dir=$cross/rust-src-${rustc_version%.*}
    if [[ ! -d $dir/usr/src/rustc-$rustc_version/library ]]; then
        mkdir -p "$cross"
        say "fetching $deb (Debian trixie-backports)"
        curl -fsSL -o "$cross/$deb" "http://deb.debian.org/debian/pool/main/r/rustc/$deb"
        echo "$sha  $cross/$deb" | sha256sum -c --quiet
        dpkg -x "$cross/$deb" "$dir"
        rm "$cross/$deb"
    fi
    echo "$dir/usr/src/rustc-$rustc_version/library"
}

case "$target" in
    x86_64)
        triple=x86_64-unknown-linux-gnu
        say "building ${bins[*]} (release)..."
        cargo build --release --locked -q "${packages[@]}"
        built=${CARGO_TARGET_DIR:-target}/release
        strip_cmd=strip
        run=() ;;
    aarch64)
        triple=aarch64-unknown-linux-gnu
        cross=${AUV_CROSS_DIR:-$HOME/.cache/auv/cross}
        need_apt aarch64-linux-gnu-gcc gcc-aarch64-linux-gnu libc6-dev-arm64-cross
        need_apt qemu-aarch64 qemu-user
        library=$(rust_src)
        export CARGO_TARGET_DIR=${AUV_CROSS_TARGET_DIR:-$HOME/.cache/auv/target-aarch64}
        say "cross-building ${bins[*]} for $triple (release; std from $library)..."
        # build-std is unstable: RUSTC_BOOTSTRAP lets this stable rustc do it, and cargo
        # takes the std sources from __CARGO_TESTS_ONLY_SRC_ROOT in place of rustup's
        # rust-src component. `test` stays in the std set so a later `cargo test` of the
        # same target reuses the build.
        __CARGO_TESTS_ONLY_SRC_ROOT=$library RUSTC_BOOTSTRAP=1 \
        CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc \
        AR_aarch64_unknown_linux_gnu=aarch64-linux-gnu-ar \
            cargo --config "target.$triple.linker=\"aarch64-linux-gnu-gcc\"" build --locked \
            --release -q -Zbuild-std=std,panic_abort,test --target "$triple" "${packages[@]}"
        built=$CARGO_TARGET_DIR/$triple/release
        strip_cmd=aarch64-linux-gnu-strip
        run=(qemu-aarch64 -L /usr/aarch64-linux-gnu) ;;
    *) say "--target must be x86_64 or aarch64, got $target"; exit 2 ;;
esac

name=auv-vehicle-$version-$target
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
root=$stage/$name
mkdir -p "$root/bin" "$root/share/auv/models" "$root/etc/auv" "$root/lib/systemd/system"
for b in "${bins[@]}"; do
    "$strip_cmd" -o "$root/bin/$b" "$built/$b"
done
cp nodes/policy/models/*.onnx "$root/share/auv/models/"
cp packaging/vehicle.env packaging/policy_node.yaml packaging/reward_node.yaml "$root/etc/auv/"
cp packaging/*.service "$root/lib/systemd/system/"
cp packaging/install.sh packaging/README.txt "$root/"
git rev-parse --short HEAD > "$root/share/auv/commit" 2>/dev/null || true

say "checking the bundle's binaries${run:+ under ${run[0]}}..."
for b in "${bins[@]}"; do
    "${run[@]}" "$root/bin/$b" --help > /dev/null \
        || { say "$b --help failed"; exit 1; }
done
"${run[@]}" "$root/bin/policy_node" check "$root"/share/auv/models/*.onnx >&2

mkdir -p "$out"
tarball=$(cd "$out" && pwd)/$name.tar.gz
tar -C "$stage" -czf "$tarball" "$name"
say "wrote $tarball ($(du -h "$tarball" | cut -f1)): unpack it on the vehicle and run ./install.sh there"

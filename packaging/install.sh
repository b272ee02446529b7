#!/bin/sh
# Installs the vehicle-side bundle: binaries and models under $PREFIX (default
# /opt/auv), the settings under /etc/auv (kept if already there: a reinstall never
# overwrites the vehicle's own), the systemd units, and a system user `auv`.
# DESTDIR=DIR installs into a staging root instead (no user, no systemctl).
# usage: sudo ./install.sh        then: edit /etc/auv/*, systemctl enable --now auv-policy
set -eu
here=$(cd "$(dirname "$0")" && pwd)
prefix=${PREFIX:-/opt/auv}
dest=${DESTDIR:-}
install -d "$dest$prefix/bin" "$dest$prefix/share/auv/models" "$dest/etc/auv" \
    "$dest/etc/systemd/system" "$dest/var/lib/auv/bags"
install -m 755 "$here"/bin/* "$dest$prefix/bin/"
install -m 644 "$here"/share/auv/models/* "$dest$prefix/share/auv/models/"
install -m 644 "$here/README.txt" "$dest$prefix/README.txt"
for f in "$here"/etc/auv/*; do
    target="$dest/etc/auv/$(basename "$f")"
    if [ -e "$target" ]; then
        echo "install.sh: keeping $target (the new one is $target.new)"
        install -m 644 "$f" "$target.new"
    else
        install -m 644 "$f" "$target"
    fi
done
for u in "$here"/lib/systemd/system/*.service; do
    sed "s|/opt/auv|$prefix|g" "$u" > "$dest/etc/systemd/system/$(basename "$u")"
done
if [ -z "$dest" ]; then
    id auv >/dev/null 2>&1 || useradd --system --home-dir /var/lib/auv --shell /usr/sbin/nologin auv
    chown auv /var/lib/auv/bags
    systemctl daemon-reload 2>/dev/null || echo "install.sh: systemctl not available; reload the units yourself"
fi
echo "install.sh: installed into ${dest:-/}; check the model with: $prefix/bin/policy_node check $prefix/share/auv/models/*.onnx"
echo "install.sh: then edit /etc/auv/vehicle.env and policy_node.yaml, and: systemctl enable --now auv-policy auv-reward auv-record"

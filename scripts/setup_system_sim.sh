#!/usr/bin/env bash
# System packages for the `maniskill` executor: SAPIEN 3 renders on the CPU only with
# Mesa >= 24.3 lavapipe (older ones lack VK_KHR_external_semaphore_fd). Idempotent.
# Debian 12 (bookworm): from bookworm-backports. Debian 13 (trixie) and later: from the main suite.
set -euo pipefail

# Nothing to do when a new enough lavapipe and the Vulkan loader are already installed.
mesa_ok() {
    local v
    v="$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null)" || return 1
    dpkg -s libvulkan1 >/dev/null 2>&1 || return 1
    dpkg --compare-versions "$v" ge 24.3
}
if mesa_ok; then
    exit 0
fi

if [ -r /etc/debian_version ]; then
    major="$(cut -d. -f1 /etc/debian_version)"
else
    echo "setup_system_sim.sh: not a Debian system (no /etc/debian_version); install Mesa >= 24.3 lavapipe (mesa-vulkan-drivers) and libvulkan1 yourself" >&2
    exit 2
fi

case "$major" in
    12|bookworm*)
        cmds=(
            "printf 'Types: deb\nURIs: http://deb.debian.org/debian\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' > /etc/apt/sources.list.d/bookworm-backports.sources"
            "apt-get update"
            "DEBIAN_FRONTEND=noninteractive apt-get install -y libusb-1.0-0"
            "DEBIAN_FRONTEND=noninteractive apt-get install -y -t bookworm-backports mesa-vulkan-drivers libvulkan1"
        )
        ;;
    *)
        cmds=(
            "apt-get update"
            "DEBIAN_FRONTEND=noninteractive apt-get install -y libusb-1.0-0 mesa-vulkan-drivers libvulkan1"
        )
        ;;
esac

if [ "$(id -u)" -ne 0 ]; then
    echo "setup_system_sim.sh: must run as root. Run these commands as root:" >&2
    for c in "${cmds[@]}"; do echo "  sudo sh -c \"$c\"" >&2; done
    exit 1
fi

# Skip the backports source if some apt source already names bookworm-backports.
for c in "${cmds[@]}"; do
    case "$c" in
        printf*bookworm-backports*)
            if grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
                continue
            fi ;;
    esac
    echo "+ $c"
    sh -c "$c"
done
echo "setup_system_sim.sh: done (Mesa: $(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || echo '?'))"

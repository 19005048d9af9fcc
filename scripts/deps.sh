#!/usr/bin/env bash
# Installs what burnish needs on Debian/Ubuntu when it is missing: the Vulkan loader,
# Mesa's lavapipe (a CPU Vulkan driver), the validation layers, glslang and SPIRV-Tools,
# and DejaVu fonts for the text of the benchmark's plots.
# Safe to run repeatedly; it does nothing when everything is present.
set -euo pipefail

packages=(libvulkan1 mesa-vulkan-drivers vulkan-validationlayers glslang-tools spirv-tools fonts-dejavu-core)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
    echo "burnish: installing ${missing[*]}" >&2
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
fi
if ! command -v cargo >/dev/null 2>&1; then
    echo "burnish: cargo not found; install a Rust toolchain (https://rustup.rs)" >&2
    exit 1
fi

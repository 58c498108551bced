#!/usr/bin/env bash
# The C firmware (main.c): the smcbench C library for thumbv7em-none-eabihf linked into a
# bare-metal C program with Debian's arm-none-eabi-gcc, then run in the loop with the
# simulated plant (examples/firmware/pil.sh) and checked bit for bit against the f32
# simulation. Installs the cross compiler and QEMU from Debian when missing, with timeouts.
#   examples/firmware-c/run.sh [SMCBENCH]      (default target/debug/smcbench)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
host_target="${CARGO_TARGET_DIR:-$root/target}"
smcbench="${1:-$host_target/debug/smcbench}"

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
missing=""
command -v arm-none-eabi-gcc > /dev/null || missing="gcc-arm-none-eabi"
command -v qemu-system-arm > /dev/null || missing="$missing qemu-system-arm"
if [ -n "$missing" ]; then
    timeout 600 $sudo apt-get update -q || true
    # shellcheck disable=SC2086 # the package list
    DEBIAN_FRONTEND=noninteractive timeout 900 $sudo apt-get install -y -q --no-install-recommends $missing
fi
arm-none-eabi-gcc --version | head -1

echo "== the C library for thumbv7em-none-eabihf"
timeout 300 rustup target add thumbv7em-none-eabihf
(cd "$root" && CARGO_TARGET_DIR="$host_target" timeout 900 cargo build --release -p smcbench-ffi \
    --target thumbv7em-none-eabihf)
lib="$host_target/thumbv7em-none-eabihf/release/libsmcbench_ffi.a"

echo "== main.c + libsmcbench_ffi.a with arm-none-eabi-gcc"
out="$host_target/firmware-c"
mkdir -p "$out"
elf="$out/pil-c.elf"
# the Cortex-M4F's hard-float ABI, as the Rust target's; no C library (-nostdlib), libgcc only
arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -std=c11 \
    -Wall -Wextra -Werror -ffreestanding -ffunction-sections -fdata-sections \
    -I"$root/include" -nostdlib -T "$here/link.ld" -Wl,--gc-sections -Wl,-z,noexecstack \
    -o "$elf" "$here/main.c" "$lib" -lgcc
arm-none-eabi-size "$elf"

"$root/examples/firmware/pil.sh" "$smcbench" "$elf"

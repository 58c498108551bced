//! The processor-in-the-loop firmware (docs/pil.md): `smcbench pil --firmware` runs it under
//! QEMU and closes the loop over the UART with the simulated plant. It answers every sample
//! with the C ABI's single-precision loop, built from the parameters the host sends.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use smcbench_firmware::{serve, Fault};

#[entry]
fn main() -> ! {
    serve(|_, _| Fault::None)
}

//! Replays the error sequence a C program logged through the Rust core (not through the C
//! ABI) and prints the core's outputs in the same format, for a byte-for-byte comparison
//! (examples/c/run.sh).
//!
//! ```text
//! cargo run -p smcbench-ffi --example replay -- f64|f32 < log.txt > rust.txt
//! ```
//!
//! Input and output lines: `e u_sm sigma w sigma_m branch valid`, numbers as the hexadecimal
//! bits of f64 (16 digits) or f32 (8 digits). Only the first column is read.

use std::io::{BufRead, Write};

use smcbench_core::controller::{AnyController, ControlLoop};
use smcbench_core::{DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, Surface};

/// The paper's ES-SOSMC as the core builds it (the C side uses `smc_params_default`).
fn paper_loop() -> ControlLoop<AnyController<f64>, f64> {
    let law = EsSosmc::new(
        EsSosmcParams {
            detector: DetectorKind::Stall {
                window: 100,
                band: 5e-4,
            },
            ..EsSosmcParams::default()
        },
        Surface::terminal(1.2, 0.538, 3.28, 0.8).expect("valid surface"),
    )
    .expect("valid law");
    ControlLoop::new(EstimatorParams::default(), AnyController::EsSosmc(law)).expect("valid loop")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let single = match mode.as_str() {
        "f64" => false,
        "f32" => true,
        _ => return Err("usage: replay f64|f32 < log.txt".into()),
    };
    let mut l64 = paper_loop();
    let mut l32 = paper_loop().cast::<f32>()?;
    let out = std::io::stdout();
    let mut out = std::io::BufWriter::new(out.lock());
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line?;
        let first = line
            .split_whitespace()
            .next()
            .ok_or_else(|| format!("line {}: empty", i + 1))?;
        // the five floats as hex bit patterns (8 digits for f32, 16 for f64), then branch, valid
        let (bits, width, branch, valid) = if single {
            let e = f32::from_bits(u32::from_str_radix(first, 16)?);
            let s = l32.update(e);
            let b = [e, s.u_sm, s.sigma, s.w, s.sigma_m].map(|v| u64::from(v.to_bits()));
            (b, 8, s.branch, s.valid)
        } else {
            let e = f64::from_bits(u64::from_str_radix(first, 16)?);
            let s = l64.update(e);
            let b = [e, s.u_sm, s.sigma, s.w, s.sigma_m].map(f64::to_bits);
            (b, 16, s.branch, s.valid)
        };
        for b in bits {
            write!(out, "{b:0width$x} ")?;
        }
        writeln!(out, "{} {}", branch.code(), valid as i32)?;
    }
    out.flush()?;
    Ok(())
}
